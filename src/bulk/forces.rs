//! Contact forces. Each contact writes its loads into a contact-indexed array (the
//! pair list is sorted by (i, j)); each particle then gathers its loads in a fixed
//! order (pair contacts by index, then wall contacts by key). No atomics, no
//! per-thread sums: the result is bit-identical for any number of rayon threads.

use glam::DVec3;
use rayon::prelude::*;

use super::neighbour::Adjacency;
use super::state::{Species, System};
use super::wall::{Feature, Shape, WallHit};
use crate::contact::{Body, ContactLaw, Kinematics, LawConstants, PairParams, evaluate};

/// Law constants per species pair and per (wall, species), computed once
/// (the role of YADE's Ip2 functors and LIGGGHTS' type-pair matrices).
#[derive(Debug, Clone)]
pub struct Interactions {
    n_species: usize,
    walls: usize,
    pp: Vec<LawConstants>,
    pw: Vec<LawConstants>,
}

fn sphere(s: &Species) -> Body {
    Body::Sphere {
        radius_m: s.radius_m,
        material: s.material,
    }
}

impl Interactions {
    /// Builds the tables for the species and walls of `sys`.
    pub fn new(sys: &System) -> Self {
        let sp = &sys.setup.species;
        let ns = sp.len();
        let mut pp = Vec::with_capacity(ns * ns);
        for a in sp {
            for b in sp {
                pp.push(
                    sys.setup
                        .particle_law
                        .constants(PairParams::mix(&sphere(a), &sphere(b))),
                );
            }
        }
        let mut pw = Vec::with_capacity(ns * sys.walls.len());
        for w in &sys.walls {
            for a in sp {
                pw.push(sys.setup.wall_law.constants(PairParams::mix(
                    &sphere(a),
                    &Body::Wall {
                        material: w.material,
                    },
                )));
            }
        }
        Self {
            n_species: ns,
            walls: sys.walls.len(),
            pp,
            pw,
        }
    }

    /// True when the tables no longer match the system (walls added).
    pub fn stale(&self, sys: &System) -> bool {
        self.walls != sys.walls.len() || self.n_species != sys.setup.species.len()
    }

    /// Constants of a species pair.
    pub fn pair(&self, si: u32, sj: u32) -> &LawConstants {
        &self.pp[si as usize * self.n_species + sj as usize]
    }

    /// Constants of species `s` against wall `w`.
    pub fn wall(&self, w: u32, s: u32) -> &LawConstants {
        &self.pw[w as usize * self.n_species + s as usize]
    }
}

/// Loads of one sphere–sphere contact.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairLoad {
    /// Force on i [N] (j gets −f).
    pub force: DVec3,
    /// Torque on i [N·m].
    pub torque_i: DVec3,
    /// Torque on j [N·m].
    pub torque_j: DVec3,
}

/// What a contact reads of one particle, packed per step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Packed {
    x: DVec3,
    r: f64,
    v: DVec3,
    species: u32,
    w: DVec3,
}

/// Loads of one sphere–wall contact.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WallLoad {
    /// Force on the particle [N] (the wall gets −f).
    pub force: DVec3,
    /// Torque on the particle [N·m].
    pub torque: DVec3,
    /// True while in contact.
    pub touching: bool,
}

/// Scratch buffers of the force stage.
#[derive(Debug, Clone, Default)]
pub struct ForceBuffers {
    /// One load per pair contact.
    pub pair: Vec<PairLoad>,
    /// One load per wall contact.
    pub wall: Vec<WallLoad>,
    hits: Vec<WallHit>,
    skip: Vec<bool>,
    packed: Vec<Packed>,
}

/// Kinematics of a contact from the contact-point velocities (lever arm = radius,
/// as the two-particle drivers).
#[inline]
#[allow(clippy::too_many_arguments)]
fn kinematics(
    overlap: f64,
    n: DVec3,
    vi: DVec3,
    wi: DVec3,
    ri: f64,
    vj: DVec3,
    wj: DVec3,
    rj: f64,
) -> Kinematics {
    let vc = (vi + wi.cross(n * ri)) - (vj + wj.cross(-n * rj));
    let rate = vc.dot(n);
    Kinematics {
        overlap,
        overlap_rate: rate,
        normal: n,
        tangential_velocity: vc - n * rate,
        relative_angular_velocity: wi - wj,
    }
}

/// Evaluates every sphere–sphere contact into `buf.pair`.
pub fn pair_forces(
    sys: &mut System,
    inter: &Interactions,
    law: &ContactLaw,
    buf: &mut ForceBuffers,
) {
    let dt = sys.setup.time_step_s;
    let p = &sys.particles;
    // Pack what a contact reads into one record per particle (2 cache lines instead
    // of 6 scattered reads for each partner).
    buf.packed.resize(p.len(), Packed::default());
    buf.packed
        .par_iter_mut()
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, b)| {
            *b = Packed {
                x: p.position[i],
                r: p.radius[i],
                v: p.velocity[i],
                species: p.species[i],
                w: p.angular_velocity[i],
            }
        });
    let packed = &buf.packed;
    let pc = &mut sys.pair_contacts;
    buf.pair.resize(pc.pairs.len(), PairLoad::default());
    pc.pairs
        .par_iter()
        .zip(pc.states.par_iter_mut())
        .zip(buf.pair.par_iter_mut())
        .with_min_len(256)
        .for_each(|((&(i, j), st), out)| {
            let (a, b) = (&packed[i as usize], &packed[j as usize]);
            let d = b.x - a.x;
            let (ri, rj) = (a.r, b.r);
            let dist2 = d.length_squared();
            let sum = ri + rj;
            if dist2 >= sum * sum {
                if st.normal.evaluations != 0 {
                    st.reset();
                }
                *out = PairLoad::default();
                return;
            }
            let dist = dist2.sqrt();
            let n = d / dist;
            let kin = kinematics(sum - dist, n, a.v, a.w, ri, b.v, b.w, rj);
            let k = inter.pair(a.species, b.species);
            let f = evaluate(law, k, &kin, st, dt);
            let cross = n.cross(f.tangential);
            *out = PairLoad {
                force: f.tangential - n * f.normal,
                torque_i: cross * ri + f.rolling_torque,
                torque_j: cross * rj - f.rolling_torque,
            };
        });
}

/// Evaluates every sphere–wall contact into `buf.wall`. Mesh contacts of one
/// particle with one mesh are de-duplicated: an edge/vertex contact is dropped when
/// a face of the same mesh touches, or when an earlier edge/vertex contact has the
/// same closest point (the shared edge of two triangles).
pub fn wall_forces(
    sys: &mut System,
    inter: &Interactions,
    law: &ContactLaw,
    buf: &mut ForceBuffers,
) {
    let dt = sys.setup.time_step_s;
    let p = &sys.particles;
    let walls = &sys.walls;
    let wc = &mut sys.wall_contacts;
    let keys = &wc.keys;
    buf.hits.resize(
        keys.len(),
        WallHit {
            overlap: 0.0,
            normal: DVec3::Z,
            point: DVec3::ZERO,
            feature: Feature::Face,
        },
    );
    buf.skip.resize(keys.len(), false);
    buf.wall.resize(keys.len(), WallLoad::default());
    buf.hits
        .par_iter_mut()
        .zip(keys.par_iter())
        .with_min_len(256)
        .for_each(|(h, &(i, w, prim))| {
            *h = walls[w as usize].hit(prim as usize, p.position[i as usize], p.radius[i as usize]);
        });
    let hits = &buf.hits;
    buf.skip
        .par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .for_each(|(k, s)| {
            let (i, w, _) = keys[k];
            let wall = &walls[w as usize];
            *s = !wall.active;
            if *s
                || !matches!(wall.shape, Shape::Mesh { .. })
                || hits[k].overlap <= 0.0
                || hits[k].feature == Feature::Face
            {
                return;
            }
            let tol = 1e-6 * p.radius[i as usize];
            let same = |m: usize| keys[m].0 == i && keys[m].1 == w;
            let mut m = k;
            while m > 0 && same(m - 1) {
                m -= 1;
            }
            while m < keys.len() && same(m) {
                let o = &hits[m];
                if m != k
                    && o.overlap > 0.0
                    && (o.feature == Feature::Face
                        || (m < k && (o.point - hits[k].point).length() < tol))
                {
                    *s = true;
                    return;
                }
                m += 1;
            }
        });
    let skip = &buf.skip;
    wc.states
        .par_iter_mut()
        .zip(buf.wall.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(k, (st, out))| {
            let (i, w, _) = keys[k];
            let h = &hits[k];
            if skip[k] || h.overlap <= 0.0 {
                if st.normal.evaluations != 0 {
                    st.reset();
                }
                *out = WallLoad::default();
                return;
            }
            let iu = i as usize;
            let wall = &walls[w as usize];
            let ri = p.radius[iu];
            let kin = kinematics(
                h.overlap,
                h.normal,
                p.velocity[iu],
                p.angular_velocity[iu],
                ri,
                wall.velocity,
                DVec3::ZERO,
                0.0,
            );
            let f = evaluate(law, inter.wall(w, p.species[iu]), &kin, st, dt);
            *out = WallLoad {
                force: f.tangential - h.normal * f.normal,
                torque: h.normal.cross(f.tangential) * ri + f.rolling_torque,
                touching: true,
            };
        });
}

/// Gathers forces and torques per particle (gravity included) in a fixed order,
/// and sums the force on each wall in key order.
pub fn gather(sys: &mut System, adj: &Adjacency, buf: &ForceBuffers) {
    let g = sys.setup.gravity;
    let p = &mut sys.particles;
    let (pair, wall) = (&buf.pair, &buf.wall);
    p.force
        .par_iter_mut()
        .zip(p.torque.par_iter_mut())
        .zip(p.mass.par_iter())
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, ((f, t), m))| {
            let mut fs = g * *m;
            let mut ts = DVec3::ZERO;
            for &e in &adj.entries[adj.start[i] as usize..adj.start[i + 1] as usize] {
                let l = &pair[(e >> 1) as usize];
                if e & 1 == 0 {
                    fs += l.force;
                    ts += l.torque_i;
                } else {
                    fs -= l.force;
                    ts += l.torque_j;
                }
            }
            for l in &wall[adj.wall_start[i] as usize..adj.wall_start[i + 1] as usize] {
                fs += l.force;
                ts += l.torque;
            }
            *f = fs;
            *t = ts;
        });
    for w in sys.walls.iter_mut() {
        w.force = DVec3::ZERO;
    }
    for (k, &(_, w, _)) in sys.wall_contacts.keys.iter().enumerate() {
        sys.walls[w as usize].force -= wall[k].force;
    }
}
