//! Rigid clumps of spheres (multi-sphere particles: Favier et al. 1999, Eng.
//! Comput. 16:467; EDEM's multi-sphere, YADE `Clump`, LIGGGHTS `fix
//! multisphere`). The member spheres are ordinary particles for contact
//! detection and the contact law; their forces and torques are summed on the
//! clump, which moves as one rigid body, and the members are then placed and
//! given the clump's velocity field. Pairs inside one clump are never in the
//! neighbour list.
//!
//! Integration, in the stage list of [`super::step`]: the centre of mass by
//! velocity Verlet like the spheres; the rotation by half kicks of the angular
//! momentum L (lab frame) and a turn of the orientation by exp(ω Δt), with
//! ω = R I_b⁻¹ Rᵀ L from the half-step momentum at the midpoint orientation (the
//! rotational leapfrog of Allen & Tildesley, *Computer Simulation of Liquids*,
//! 2nd ed. 2017, §3.3, with an explicit midpoint for the orientation).
//! L changes only by torques, so it is conserved to round-off for a free clump.
//!
//! Members of one clump have consecutive ids, so a clump is the id range
//! `first..first + count`.

use glam::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::forces::Packed;
use super::state::System;

/// Marks a particle that belongs to no clump.
pub const NONE: u32 = u32::MAX;

/// One rigid clump. SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Clump {
    /// First member id.
    pub first: u32,
    /// Number of members.
    pub count: u32,
    /// Centre of mass [m].
    pub position: DVec3,
    /// Velocity of the centre of mass [m/s].
    pub velocity: DVec3,
    /// Angular momentum about the centre of mass, lab frame [kg·m²/s].
    pub angular_momentum: DVec3,
    /// Orientation: body frame → lab frame.
    pub orientation: DQuat,
    /// Mass [kg].
    pub mass_kg: f64,
    /// Solid volume of the union of the members [m³].
    pub volume_m3: f64,
    /// Inverse inertia tensor about the centre of mass, body frame [1/(kg·m²)].
    pub inverse_inertia_body: DMat3,
    /// Member centres relative to the centre of mass, body frame [m].
    pub offsets: Vec<DVec3>,
}

impl Clump {
    /// Rotation matrix body → lab.
    fn rotation(&self) -> DMat3 {
        DMat3::from_quat(self.orientation)
    }

    /// Angular velocity ω = R I_b⁻¹ Rᵀ L [rad/s].
    pub fn angular_velocity(&self) -> DVec3 {
        self.angular_velocity_at(self.orientation)
    }

    /// ω = R I_b⁻¹ Rᵀ L with R of orientation `q`.
    fn angular_velocity_at(&self, q: DQuat) -> DVec3 {
        let r = DMat3::from_quat(q);
        r * (self.inverse_inertia_body * (r.transpose() * self.angular_momentum))
    }

    /// Orientation after Δt at the (half-step) angular momentum L: explicit
    /// midpoint rule, q' = exp(ω(q½) Δt) q with q½ = exp(ω(q) Δt/2) q, second
    /// order in Δt (ω depends on q through R I_b⁻¹ Rᵀ).
    fn turned(&self, dt: f64) -> DQuat {
        let q = self.orientation;
        let q_half =
            (DQuat::from_scaled_axis(self.angular_velocity() * (0.5 * dt)) * q).normalize();
        (DQuat::from_scaled_axis(self.angular_velocity_at(q_half) * dt) * q).normalize()
    }

    /// Net force and torque about the centre of mass from the members' loads,
    /// with lever arms R b_k (the members sat there when the loads were computed).
    fn loads(&self, force: &[DVec3], torque: &[DVec3]) -> (DVec3, DVec3) {
        let r = self.rotation();
        let mut f_sum = DVec3::ZERO;
        let mut t_sum = DVec3::ZERO;
        for (k, b) in self.offsets.iter().enumerate() {
            let i = self.first as usize + k;
            f_sum += force[i];
            t_sum += torque[i] + (r * *b).cross(force[i]);
        }
        (f_sum, t_sum)
    }

    /// Half kick of V and L by the loads (Δt/2 = `h`).
    fn half_kick(&mut self, force: &[DVec3], torque: &[DVec3], h: f64) {
        let (f, t) = self.loads(force, torque);
        self.velocity += f * (h / self.mass_kg);
        self.angular_momentum += t * h;
    }
}

/// The clumps of a system and, per particle, its clump.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Clumps {
    /// Clump of each particle id, [`NONE`] for a free sphere; may be shorter than
    /// the particle arrays (later free spheres).
    pub of_particle: Vec<u32>,
    /// The clumps.
    pub bodies: Vec<Clump>,
}

impl Clumps {
    /// True when the system has no clump.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Clump of particle `i`.
    pub fn of(&self, i: usize) -> Option<usize> {
        match self.of_particle.get(i) {
            Some(&c) if c != NONE => Some(c as usize),
            _ => None,
        }
    }

    /// Drops the pairs inside one clump from a sorted pair list.
    pub fn drop_internal_pairs(&self, pairs: &mut Vec<(u32, u32)>) {
        if self.is_empty() {
            return;
        }
        pairs.retain(|&(i, j)| match self.of(i as usize) {
            Some(c) => self.of(j as usize) != Some(c),
            None => true,
        });
    }
}

/// Inertia tensor about the centre of mass, body frame [kg·m²], of a clump of
/// mass `mass_kg` made of equal spheres of radius `r` at `offsets`, uniform
/// density. Two members: the exact solid of their union ([`union_of_two`]), so
/// the lens they share counts once. Otherwise Σ (M/n)[(2/5) r² 𝟙 + |b|² 𝟙 − b bᵀ]
/// (parallel-axis theorem), exact when the members do not overlap.
fn inertia_body(mass_kg: f64, r: f64, offsets: &[DVec3]) -> DMat3 {
    if let [b0, b1] = offsets {
        let (mid, half) = (0.5 * (*b0 + *b1), 0.5 * (*b1 - *b0));
        let u = union_of_two(r, half.length());
        let axis = half.normalize_or(DVec3::X);
        let ax = DMat3::from_cols(axis * axis.x, axis * axis.y, axis * axis.z);
        let rho = mass_kg / u.volume;
        let own = ax * (rho * u.axial) + (DMat3::IDENTITY - ax) * (rho * u.transverse);
        return own + parallel_axis(mass_kg, mid);
    }
    let m = mass_kg / offsets.len() as f64;
    offsets.iter().fold(DMat3::ZERO, |acc, b| {
        acc + DMat3::from_diagonal(DVec3::splat(0.4 * m * r * r)) + parallel_axis(m, *b)
    })
}

/// Steiner term m(|b|² 𝟙 − b bᵀ) of a mass `m` displaced by `b` [kg·m²].
fn parallel_axis(m: f64, b: DVec3) -> DMat3 {
    DMat3::from_diagonal(DVec3::splat(m * b.length_squared()))
        - DMat3::from_cols(b * b.x, b * b.y, b * b.z) * m
}

/// Volume and second moments (per unit density) of the union of two spheres.
#[derive(Debug, Clone, Copy, PartialEq)]
struct UnionMoments {
    /// Volume [m³].
    volume: f64,
    /// ∫ ρ⊥² dV about the axis through both centres [m⁵].
    axial: f64,
    /// ∫ (ρ⊥²/2 + x²) dV, the moment about a transverse
    /// axis through the midpoint [m⁵].
    transverse: f64,
}

/// Moments of the union of two spheres of radius `r` centred at x = ±h: twice
/// the sphere (parallel axis h) less the lens |x| ≤ r − h, which is two caps.
/// A cap is integrated in discs of radius² a² = r² − u², u = |x| + h ∈ [h, r]:
/// dV = π a² dx, axial π a⁴/2 dx, transverse π a²(a²/4 + x²) dx.
fn union_of_two(r: f64, h: f64) -> UnionMoments {
    use std::f64::consts::PI;
    let (r2, h2) = (r * r, h * h);
    // Antiderivatives in u of a², a⁴ and a²(u − h)².
    let a2 = |u: f64| r2 * u - u.powi(3) / 3.0;
    let a4 = |u: f64| r2 * r2 * u - 2.0 * r2 * u.powi(3) / 3.0 + u.powi(5) / 5.0;
    let a2x2 = |u: f64| {
        r2 * u.powi(3) / 3.0 - h * r2 * u * u + r2 * h2 * u - u.powi(5) / 5.0 + h * u.powi(4) / 2.0
            - h2 * u.powi(3) / 3.0
    };
    // Apart spheres (h ≥ r) have no lens.
    let lo = h.min(r);
    let cap_v = PI * (a2(r) - a2(lo));
    let cap_ax = 0.5 * PI * (a4(r) - a4(lo));
    let cap_tr = PI * (0.25 * (a4(r) - a4(lo)) + a2x2(r) - a2x2(lo));
    let sphere_v = 4.0 / 3.0 * PI * r.powi(3);
    let sphere_ax = 0.4 * sphere_v * r2;
    UnionMoments {
        volume: 2.0 * (sphere_v - cap_v),
        axial: 2.0 * (sphere_ax - cap_ax),
        transverse: 2.0 * (sphere_ax + sphere_v * h2 - cap_tr),
    }
}

/// Adds a clump at rest of equal members of species `species` (whose radius is
/// the member radius) with centres `centre + R(orientation) b_k`; each member
/// has mass `mass_kg / n`. Returns the clump index.
pub fn add(
    sys: &mut System,
    species: usize,
    centre: DVec3,
    orientation: DQuat,
    offsets: &[DVec3],
    mass_kg: f64,
    volume_m3: f64,
) -> usize {
    let r = sys.setup.species[species].radius_m;
    let m = mass_kg / offsets.len() as f64;
    let first = sys.particles.len();
    let c = sys.clumps.bodies.len() as u32;
    sys.clumps.of_particle.resize(first, NONE);
    for b in offsets {
        let id = sys.add_particle(species, centre + orientation * *b);
        sys.particles.mass[id] = m;
        sys.clumps.of_particle.push(c);
    }
    sys.clumps.bodies.push(Clump {
        first: first as u32,
        count: offsets.len() as u32,
        position: centre,
        velocity: DVec3::ZERO,
        angular_momentum: DVec3::ZERO,
        orientation,
        mass_kg,
        volume_m3,
        inverse_inertia_body: inertia_body(mass_kg, r, offsets).inverse(),
        offsets: offsets.to_vec(),
    });
    c as usize
}

/// Solid volume of particle `i` [m³]: its sphere, or its share of its clump's union.
pub fn particle_volume_m3(sys: &System, i: usize) -> f64 {
    match sys.clumps.of(i) {
        Some(c) => {
            let b = &sys.clumps.bodies[c];
            b.volume_m3 / b.count as f64
        }
        None => 4.0 / 3.0 * std::f64::consts::PI * sys.particles.radius[i].powi(3),
    }
}

/// Places the members of `c` and gives them the clump's velocity field
/// v = V + ω × (x − X), ω; refreshes their contact records when given.
fn place_members(c: &Clump, p: &mut super::state::Particles, mut packed: Option<&mut [Packed]>) {
    let w = c.angular_velocity();
    let r = c.rotation();
    for (k, b) in c.offsets.iter().enumerate() {
        let i = c.first as usize + k;
        let arm = r * *b;
        p.position[i] = c.position + arm;
        p.velocity[i] = c.velocity + w.cross(arm);
        p.angular_velocity[i] = w;
        if let Some(records) = packed.as_deref_mut() {
            records[i] = Packed::of(p, i);
        }
    }
}

/// First half of the step for the clumps (after the spheres'
/// `kick_drift_pack`, whose free-sphere update of the members this replaces):
/// half kick of V and L with the previous loads, drift of X, turn of the
/// orientation by exp(ω Δt), members placed and their records refreshed.
/// Returns the largest squared member displacement since the last build and
/// since the near-list refresh (`at_near`); ∞ for a reference that does not match.
pub(crate) fn kick_drift(
    sys: &mut System,
    packed: &mut [Packed],
    at_near: &[DVec3],
    dt: f64,
) -> (f64, f64) {
    let h = 0.5 * dt;
    let with_build = sys.positions_at_build.len() == sys.particles.len();
    let with_near = at_near.len() == sys.particles.len();
    let (mut max, mut max_near) = (0.0f64, 0.0f64);
    let p = &mut sys.particles;
    for c in &mut sys.clumps.bodies {
        c.half_kick(&p.force, &p.torque, h);
        c.position += c.velocity * dt;
        c.orientation = c.turned(dt);
        place_members(c, p, Some(&mut *packed));
        let members = c.first as usize..(c.first + c.count) as usize;
        let moved = |at: &[DVec3]| {
            let d2 = members
                .clone()
                .map(|i| (p.position[i] - at[i]).length_squared());
            d2.fold(0.0, f64::max)
        };
        if with_build {
            max = max.max(moved(&sys.positions_at_build));
        }
        if with_near {
            max_near = max_near.max(moved(at_near));
        }
    }
    let or_inf = |ok: bool, m: f64| if ok { m } else { f64::INFINITY };
    (or_inf(with_build, max), or_inf(with_near, max_near))
}

/// Second half of the step for the clumps (after the spheres' `gather_kick`):
/// half kick of V and L with the new loads, members' velocities set.
pub(crate) fn kick(sys: &mut System, dt: f64) {
    let h = 0.5 * dt;
    let p = &mut sys.particles;
    for c in &mut sys.clumps.bodies {
        c.half_kick(&p.force, &p.torque, h);
        place_members(c, p, None);
    }
}

/// Two equal spheres whose union has the volume of a sphere of radius R and a
/// length-to-width ratio α = (d + 2r)/(2r) ∈ [1, 2]. With the lens of two
/// spheres π(4r + d)(2r − d)²/12 and d = 2r(α − 1), the union is
/// (2π/3) r³ [4 − (1 + α)(2 − α)²], so r³ = 2R³ / [4 − (1 + α)(2 − α)²].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Dimer {
    /// Aspect ratio α (length / width) in (1, 2].
    pub aspect_ratio: f64,
}

impl Dimer {
    /// Member radius r for the volume-equivalent radius `r_eq` [m].
    pub fn member_radius(&self, r_eq: f64) -> f64 {
        let a = self.aspect_ratio;
        r_eq * (2.0 / (4.0 - (1.0 + a) * (2.0 - a).powi(2))).cbrt()
    }

    /// Centre distance d = 2r(α − 1) [m].
    pub fn separation(&self, r_eq: f64) -> f64 {
        2.0 * self.member_radius(r_eq) * (self.aspect_ratio - 1.0)
    }

    /// Radius of the smallest sphere around the dimer, r + d/2 = α r [m].
    pub fn bounding_radius(&self, r_eq: f64) -> f64 {
        self.aspect_ratio * self.member_radius(r_eq)
    }

    /// Member offsets along the body x axis [m].
    pub fn offsets(&self, r_eq: f64) -> [DVec3; 2] {
        let half = 0.5 * self.separation(r_eq);
        [DVec3::new(-half, 0.0, 0.0), DVec3::new(half, 0.0, 0.0)]
    }
}

/// Copies the free spheres and whole clumps of `old` whose centre (of mass)
/// satisfies `keep` into `new`, at rest, with their orientations; histories
/// restart. Species indices are shared.
pub fn transfer(old: &System, new: &mut System, keep: impl Fn(DVec3) -> bool) {
    let p = &old.particles;
    let mut i = 0;
    while i < p.len() {
        match old.clumps.of(i) {
            Some(c) => {
                let b = &old.clumps.bodies[c];
                if keep(b.position) {
                    add(
                        new,
                        p.species[i] as usize,
                        b.position,
                        b.orientation,
                        &b.offsets,
                        b.mass_kg,
                        b.volume_m3,
                    );
                }
                i += b.count as usize;
            }
            None => {
                if keep(p.position[i]) {
                    let id = new.add_particle(p.species[i] as usize, p.position[i]);
                    new.particles.mass[id] = p.mass[i];
                }
                i += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Union volume of two spheres (radius r, centres d apart) by integrating the
    /// cross-sections along the axis: an independent check of the lens formula.
    fn union_volume(r: f64, d: f64) -> f64 {
        let n = 200_000;
        let (z0, z1) = (-0.5 * d - r, 0.5 * d + r);
        let dz = (z1 - z0) / n as f64;
        (0..n)
            .map(|k| {
                let z = z0 + (k as f64 + 0.5) * dz;
                let a = (r * r - (z + 0.5 * d).powi(2)).max(0.0);
                let b = (r * r - (z - 0.5 * d).powi(2)).max(0.0);
                PI * a.max(b) * dz
            })
            .sum()
    }

    #[test]
    fn dimer_keeps_the_volume_of_its_sphere() {
        let r_eq: f64 = 1e-3;
        let sphere = 4.0 / 3.0 * PI * r_eq.powi(3);
        for a in [1.0, 1.25, 1.5, 1.8, 2.0] {
            let d = Dimer { aspect_ratio: a };
            let (r, sep) = (d.member_radius(r_eq), d.separation(r_eq));
            assert!(
                (union_volume(r, sep) / sphere - 1.0).abs() < 1e-6,
                "α = {a}"
            );
            assert!(((sep + 2.0 * r) / (2.0 * r) - a).abs() < 1e-12);
        }
        // Limits: α = 1 is the sphere; α = 2 two touching spheres of half the volume.
        assert_eq!(Dimer { aspect_ratio: 1.0 }.member_radius(r_eq), r_eq);
        let r2 = Dimer { aspect_ratio: 2.0 }.member_radius(r_eq);
        assert!((r2 - r_eq / 2f64.cbrt()).abs() < 1e-15);
    }

    #[test]
    fn apart_members_have_the_parallel_axis_inertia() {
        // Two spheres M/2, r at ±h on x, h ≥ r (no lens): I_xx = 2(2/5)(M/2)r²,
        // I_yy = I_zz = I_xx + M h².
        let (mass, r) = (4.0, 0.5);
        for h in [0.5, 0.8] {
            let i = inertia_body(
                mass,
                r,
                &[DVec3::new(-h, 0.0, 0.0), DVec3::new(h, 0.0, 0.0)],
            );
            let ixx = 0.4 * mass * r * r;
            assert!((i.x_axis.x - ixx).abs() < 1e-14, "h = {h}");
            assert!((i.y_axis.y - (ixx + mass * h * h)).abs() < 1e-14);
            assert!((i.z_axis.z - (ixx + mass * h * h)).abs() < 1e-14);
            assert!(i.x_axis.y.abs() + i.x_axis.z.abs() + i.y_axis.z.abs() < 1e-15);
        }
    }

    /// Axial and transverse moments of the union (unit density) by discs along
    /// the axis: radius² = the larger of the two spheres' cross-sections.
    fn union_moments_by_discs(r: f64, h: f64) -> (f64, f64) {
        let n = 200_000;
        let (z0, z1) = (-h - r, h + r);
        let dz = (z1 - z0) / n as f64;
        (0..n)
            .map(|k| {
                let z = z0 + (k as f64 + 0.5) * dz;
                let a2 = (r * r - (z + h).powi(2))
                    .max(r * r - (z - h).powi(2))
                    .max(0.0);
                (0.5 * PI * a2 * a2 * dz, PI * a2 * (0.25 * a2 + z * z) * dz)
            })
            .fold((0.0, 0.0), |(x, y), (a, b)| (x + a, y + b))
    }

    #[test]
    fn overlapping_dimer_counts_its_lens_once() {
        let r_eq = 1e-3;
        let sphere_v = 4.0 / 3.0 * PI * r_eq * r_eq * r_eq;
        for a in [1.0, 1.2, 1.6, 2.0] {
            let d = Dimer { aspect_ratio: a };
            let (r, h) = (d.member_radius(r_eq), 0.5 * d.separation(r_eq));
            let u = union_of_two(r, h);
            assert!((u.volume / sphere_v - 1.0).abs() < 1e-12, "α = {a}");
            let (ax, tr) = union_moments_by_discs(r, h);
            assert!(
                (u.axial / ax - 1.0).abs() < 1e-6,
                "α = {a}: {} vs {ax}",
                u.axial
            );
            assert!(
                (u.transverse / tr - 1.0).abs() < 1e-6,
                "α = {a}: {} vs {tr}",
                u.transverse
            );
        }
        // α = 1: one sphere, I = (2/5) M R² about every axis.
        let mass = 2.0;
        let i = inertia_body(mass, r_eq, &[DVec3::ZERO, DVec3::ZERO]);
        let want = 0.4 * mass * r_eq * r_eq;
        for k in 0..3 {
            assert!((i.col(k)[k] / want - 1.0).abs() < 1e-12);
        }
        // The lens counted twice (member masses M/2) puts too much mass near the
        // middle and understates the transverse moment: α = 1.5.
        let d = Dimer { aspect_ratio: 1.5 };
        let (r, h) = (d.member_radius(r_eq), 0.5 * d.separation(r_eq));
        let exact = inertia_body(mass, r, &d.offsets(r_eq));
        let twice = 0.4 * mass * r * r + mass * h * h;
        assert!(
            exact.y_axis.y > twice * 1.01,
            "{} vs {twice}",
            exact.y_axis.y
        );
    }

    fn system() -> System {
        use crate::bulk::{Setup, Species};
        use crate::contact::{ContactLaw, Material, Rolling};
        let law = ContactLaw::hertz_mindlin(0.5, 0.5, Rolling::default());
        System::new(Setup {
            species: vec![Species {
                radius_m: 1e-3,
                material: Material::from_shear_modulus(1e6, 0.3, 1000.0),
            }],
            particle_law: law,
            wall_law: law,
            gravity: DVec3::ZERO,
            time_step_s: 1e-6,
            skin_m: 1e-4,
        })
    }

    #[test]
    fn transfer_keeps_whole_clumps_by_their_centre_of_mass() {
        let mut old = system();
        let offsets = [DVec3::new(-8e-4, 0.0, 0.0), DVec3::new(8e-4, 0.0, 0.0)];
        old.add_particle(0, DVec3::new(0.0, 0.0, 1e-3));
        // Tilted so that its upper member lies above the cut while its centre is below.
        let q = DQuat::from_rotation_y(-1.2);
        add(
            &mut old,
            0,
            DVec3::new(5e-3, 0.0, 1.9e-3),
            q,
            &offsets,
            1e-5,
            1e-9,
        );
        old.add_particle(0, DVec3::new(1e-2, 0.0, 3e-3));
        add(
            &mut old,
            0,
            DVec3::new(2e-2, 0.0, 3e-3),
            DQuat::IDENTITY,
            &offsets,
            1e-5,
            1e-9,
        );
        assert!(old.particles.position[2].z > 2e-3);
        let mut new = system();
        transfer(&old, &mut new, |x| x.z <= 2e-3);
        // Kept: the low sphere and the whole tilted clump; dropped: the high sphere and clump.
        assert_eq!(new.particles.len(), 3);
        assert_eq!(new.clumps.bodies.len(), 1);
        assert_eq!(new.clumps.of(0), None);
        assert_eq!((new.clumps.of(1), new.clumps.of(2)), (Some(0), Some(0)));
        assert_eq!(new.particles.position[1], old.particles.position[1]);
        assert_eq!(new.particles.mass[2], 0.5e-5);
        assert_eq!(particle_volume_m3(&new, 2), 0.5e-9);
        // The internal pair is never listed.
        let mut pairs = vec![(0, 1), (1, 2), (0, 2)];
        new.clumps.drop_internal_pairs(&mut pairs);
        assert_eq!(pairs, vec![(0, 1), (0, 2)]);
    }
}
