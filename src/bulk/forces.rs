//! Contact forces. Each contact writes its loads into a contact-indexed array (the
//! pair list is sorted by (i, j)); each particle then gathers its loads in a fixed
//! order (pair contacts by index, then wall contacts by key). The batched laws
//! instead sum their loads per particle in two parts of the pair list whose bounds
//! do not depend on the threads ([`pair_parts`]). No atomics, no per-thread sums:
//! the result is bit-identical for any number of rayon threads.

use std::time::{Duration, Instant};

use glam::DVec3;
use rayon::prelude::*;

use super::near::{self, NearList};
use super::neighbour::Adjacency;
use super::state::{PairContacts, Particles, Species, System, WallContacts, WallKey, add_on_table};
use super::wall::{Feature, Shape, Wall, WallHit};
use crate::contact::{
    Body, CohesionHistory, ContactLaw, ContactState, Kinematics, LawConstants, PairParams,
    RollingModel, batch, evaluate,
};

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

/// Loads of one sphere–sphere contact (48 bytes: the gather reads one per contact
/// of each particle). The rolling torque, when the law has one, is kept apart
/// ([`ForceBuffers::rolling`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairLoad {
    /// Force on i [N] (j gets −f).
    pub force: DVec3,
    /// n × F_t [N]: the friction torque on either sphere is its radius (the lever
    /// arm) times this, the same for i and j since both levers point at the contact.
    pub lever: DVec3,
}

/// What a contact reads of one particle, packed per step (by the first half of the
/// step, [`super::integrate::kick_drift_pack`], or by [`pack`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Packed {
    pub(crate) x: DVec3,
    pub(crate) r: f64,
    pub(crate) v: DVec3,
    pub(crate) species: u32,
    pub(crate) w: DVec3,
}

impl Packed {
    /// The record of particle `i`.
    #[inline]
    pub(crate) fn of(p: &Particles, i: usize) -> Self {
        Self {
            x: p.position[i],
            r: p.radius[i],
            v: p.velocity[i],
            species: p.species[i],
            w: p.angular_velocity[i],
        }
    }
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
    /// One load per pair contact (a batched law leaves its touching contacts'
    /// loads out: they go to `sums` and `hi`).
    pub pair: Vec<PairLoad>,
    /// Rolling torque on i per pair contact [N·m] (j gets −M): empty unless the
    /// particle law has rolling resistance.
    pub rolling: Vec<DVec3>,
    /// One load per wall contact.
    pub wall: Vec<WallLoad>,
    hits: Vec<WallHit>,
    skip: Vec<bool>,
    pub(crate) packed: Vec<Packed>,
    /// Per pair contact: touching in the last evaluation (its history is not the
    /// fresh state and its load is valid). Apart pairs (most of the Verlet list)
    /// then cost neither a history read nor a load write or gather.
    touching: Vec<bool>,
    /// Neighbour build (`System::builds`) that `touching` was derived for.
    touching_build: Option<u64>,
    /// Per particle: the pair forces [N] and torques [N·m] of the first part of a
    /// batched pair stage, summed from zero in contact order ([`Scatter`]).
    sums: Vec<(DVec3, DVec3)>,
    /// The same for the second part; zero below `hi_base`.
    hi: Vec<(DVec3, DVec3)>,
    /// The i of the second part's first pair: its pairs touch no particle below.
    hi_base: usize,
    /// `sums` and `hi` are zero (the gather zeroes what it read, so the next pair
    /// stage need not).
    sums_zero: bool,
    /// The last pair stage summed into `sums` and `hi` (and left `pair` stale for
    /// the touching contacts); the gather then starts from their sum.
    scattered: bool,
    /// The pairs the batched pair stage reads ([`NearList`]).
    pub(crate) near: NearList,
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
    Kinematics::of_spheres(overlap, n, vi - vj, wi * ri + wj * rj, wi - wj)
}

/// Packs what a contact reads into one record per particle (2 cache lines instead
/// of 6 scattered reads for each partner). The time step does this inside its first
/// half kick; this is for force evaluations outside a step.
pub fn pack(sys: &System, buf: &mut ForceBuffers) {
    let p = &sys.particles;
    buf.packed.resize(p.len(), Packed::default());
    buf.packed
        .par_iter_mut()
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, b)| *b = Packed::of(p, i));
}

/// Evaluates every sphere–sphere contact into `buf.pair` (a batched law: into the
/// per-particle sums of [`pair_parts`], its touching loads left out of `buf.pair`).
/// `buf.packed` must hold the current particle state ([`pack`]). A pair that stays apart is neither read
/// nor written: its history is fresh and its load zero since it separated (or
/// since the rebuild, [`refresh_touching`]). The add-on side table is read only
/// when the law has an add-on.
pub fn pair_forces(
    sys: &mut System,
    inter: &Interactions,
    law: &ContactLaw,
    buf: &mut ForceBuffers,
) {
    debug_assert_eq!(buf.packed.len(), sys.particles.len());
    let dt = sys.setup.time_step_s;
    let (pair, _) = buf.stages();
    pair_stage(
        &mut sys.pair_contacts,
        (sys.builds, sys.setup.skin_m),
        pair,
        (inter, law),
        dt,
        || Duration::ZERO,
    );
}

/// Sphere–sphere and sphere–wall contacts in one fork–join: the two stages write
/// disjoint slots and read nothing the other writes, so running them side by
/// side (`rayon::join`) gives the same bits as running them one after the other,
/// and the wall stage, too small to split well on its own, fills the idle
/// workers of the pair stage. Returns the time of each (they overlap: with a
/// batched pair law the pair time includes the wall stage, run beside the pair
/// list's first part).
pub fn contact_forces(
    sys: &mut System,
    inter: &Interactions,
    laws: (&ContactLaw, &ContactLaw),
    buf: &mut ForceBuffers,
) -> (std::time::Duration, std::time::Duration) {
    debug_assert_eq!(buf.packed.len(), sys.particles.len());
    let dt = sys.setup.time_step_s;
    let System {
        particles,
        walls,
        pair_contacts,
        wall_contacts,
        builds,
        setup,
        ..
    } = sys;
    let (pair, wall) = buf.stages();
    let builds = *builds;
    let particles = &*particles;
    let beside = move || {
        let t0 = Instant::now();
        wall_stage(particles, walls, wall_contacts, wall, inter, laws.1, dt);
        t0.elapsed()
    };
    let list = (builds, setup.skin_m);
    pair_stage(pair_contacts, list, pair, (inter, laws.0), dt, beside)
}

/// The buffers the pair stage uses.
struct PairBuffers<'a> {
    packed: &'a [Packed],
    loads: &'a mut Vec<PairLoad>,
    rolling: &'a mut Vec<DVec3>,
    touching: &'a mut Vec<bool>,
    touching_build: &'a mut Option<u64>,
    sums: &'a mut Vec<(DVec3, DVec3)>,
    hi: &'a mut Vec<(DVec3, DVec3)>,
    hi_base: &'a mut usize,
    sums_zero: &'a mut bool,
    scattered: &'a mut bool,
    near: &'a mut NearList,
}

/// The buffers the wall stage uses.
struct WallBuffers<'a> {
    packed: &'a [Packed],
    loads: &'a mut Vec<WallLoad>,
    hits: &'a mut Vec<WallHit>,
    skip: &'a mut Vec<bool>,
}

impl ForceBuffers {
    /// Splits the buffers into the pair stage's and the wall stage's.
    fn stages(&mut self) -> (PairBuffers<'_>, WallBuffers<'_>) {
        (
            PairBuffers {
                packed: &self.packed,
                loads: &mut self.pair,
                rolling: &mut self.rolling,
                touching: &mut self.touching,
                touching_build: &mut self.touching_build,
                sums: &mut self.sums,
                hi: &mut self.hi,
                hi_base: &mut self.hi_base,
                sums_zero: &mut self.sums_zero,
                scattered: &mut self.scattered,
                near: &mut self.near,
            },
            WallBuffers {
                packed: &self.packed,
                loads: &mut self.wall,
                hits: &mut self.hits,
                skip: &mut self.skip,
            },
        )
    }
}

/// [`pair_forces`] on the parts it needs; `(builds, skin)`: the neighbour build
/// and the Verlet skin [m]. `beside` (the wall stage) runs side by side with it;
/// returns the time of each [s].
fn pair_stage<W: FnOnce() -> Duration + Send>(
    pc: &mut PairContacts,
    (builds, skin): (u64, f64),
    buf: PairBuffers<'_>,
    (inter, law): (&Interactions, &ContactLaw),
    dt: f64,
    beside: W,
) -> (Duration, Duration) {
    // Capillary bridges and bonds load some pairs while apart (`pair_load`).
    let cohesive = add_on_table(law, &mut pc.cohesion, pc.pairs.len());
    let PairBuffers {
        packed,
        loads,
        rolling,
        touching,
        touching_build,
        sums,
        hi,
        hi_base,
        sums_zero,
        scattered,
        near,
    } = buf;
    let n = pc.pairs.len();
    let rolling_on = law.rolling.model != RollingModel::None;
    rolling.resize(if rolling_on { n } else { 0 }, DVec3::ZERO);
    if rolling_on && *touching_build != Some(builds) {
        rolling.fill(DVec3::ZERO);
    }
    refresh_touching(pc, builds, loads, touching, touching_build);
    loads.resize(n, PairLoad::default());
    let batched = batch::batchable(law);
    *scattered = batched;
    if batched {
        // Only the near pairs can touch (`NearList`); the others are apart. A stale
        // list is taken afresh in the same pass as the forces, over every pair.
        let gap = near.gap_m(skin);
        let refresh = near.stale(builds, gap, packed.len());
        if refresh {
            near.restart(packed, builds, gap);
        }
        let rows = PairRows {
            pairs: &pc.pairs,
            states: &mut pc.states,
            outs: loads,
            touching,
            rolling: None,
        };
        let t0 = Instant::now();
        let len = packed.len();
        if !*sums_zero || sums.len() != len || hi.len() != len {
            for s in [&mut *sums, &mut *hi] {
                s.clear();
                s.resize(len, (DVec3::ZERO, DVec3::ZERO));
            }
        }
        *sums_zero = false;
        let sums = (&mut sums[..], &mut hi[..], hi_base);
        let t_wall = pair_parts(
            (law, inter, packed, dt),
            rows,
            (near, refresh, gap),
            sums,
            beside,
        );
        return (t0.elapsed(), t_wall);
    }
    let (t_pair, t_wall) = rayon::join(
        move || {
            let t0 = Instant::now();
            let ctx = (law, inter, packed, dt);
            pair_table(
                pc,
                (&mut loads[..], &mut rolling[..], &mut touching[..]),
                cohesive,
                ctx,
            );
            t0.elapsed()
        },
        beside,
    );
    (t_pair, t_wall)
}

/// The two parts' per-particle sums (zero on entry) and the first particle the
/// second part touches.
type Sums<'a> = (
    &'a mut [(DVec3, DVec3)],
    &'a mut [(DVec3, DVec3)],
    &'a mut usize,
);

/// The batched pair stage in two parts split at the middle of the pair list (of
/// the neighbour build), whatever the threads and the near gap. Part
/// A sums its loads per particle into `sums`, part B into `hi`, both from zero;
/// B's pairs (sorted by (i, j), j > i) touch no particle below its first pair's i.
/// The gather adds weight, A's sum and B's sum in this order, so every particle's
/// sum has the same terms in the same order on one thread or two, and two threads
/// add the loads as they come (no load table, no gather of it). `beside` (the wall
/// stage) is queued behind part A, so the worker that finishes first takes it (or
/// its chunks) while the other completes its part; returns its time.
fn pair_parts<W: FnOnce() -> Duration + Send>(
    ctx: (&ContactLaw, &Interactions, &[Packed], f64),
    rows: PairRows<'_>,
    (near, refresh, gap): (&mut NearList, bool, f64),
    out: Sums<'_>,
    beside: W,
) -> Duration {
    let (law, inter, packed, dt) = ctx;
    // The middle of the pair list, not of the near list: the bits must not depend
    // on the near gap either.
    let split = rows.pairs.len() / 2;
    let middle = near.contacts.partition_point(|&k| (k as usize) < split);
    let base = rows.pairs.get(split).map_or(packed.len(), |p| p.0 as usize);
    let (a, b) = rows.split_at(split);
    near.pieces.resize_with(2, Vec::new);
    let (va, vb) = match refresh {
        true => {
            let (p0, p1) = near.pieces.split_at_mut(1);
            let (p0, p1) = (&mut p0[0], &mut p1[0]);
            (Visit::Refresh(0, gap, p0), Visit::Refresh(split, gap, p1))
        }
        false => {
            let (ca, cb) = near.contacts.split_at(middle);
            (Visit::Near(ca, 0), Visit::Near(cb, split))
        }
    };
    let (sums, hi, hi_base) = out;
    *hi_base = base;
    let part_a = move || pair_rows_batched(law, inter, packed, (a, va), sums, dt);
    let part_b = move || pair_rows_batched(law, inter, packed, (b, vb), hi, dt);
    let ((_, t_wall), _) = rayon::join(move || rayon::join(part_a, beside), part_b);
    if refresh {
        near.join_pieces();
    }
    t_wall
}

/// The pair stage of a law the lanes do not take: every pair into the load table
/// (and the rolling table), in parallel chunks; `cohesive`: the law has an add-on.
fn pair_table(
    pc: &mut PairContacts,
    (loads, rolling, touching): (&mut [PairLoad], &mut [DVec3], &mut [bool]),
    cohesive: bool,
    (law, inter, packed, dt): (&ContactLaw, &Interactions, &[Packed], f64),
) {
    let n = pc.pairs.len();
    // The rolling table, chunk by chunk, or no chunk at all (`None`) without rolling.
    let mut roll: Vec<Option<&mut [DVec3]>> = rolling.chunks_mut(PAIR_CHUNK).map(Some).collect();
    roll.resize_with(n.div_ceil(PAIR_CHUNK), || None);
    let chunks = pc
        .pairs
        .par_chunks(PAIR_CHUNK)
        .zip(pc.states.par_chunks_mut(PAIR_CHUNK))
        .zip(loads.par_chunks_mut(PAIR_CHUNK))
        .zip(touching.par_chunks_mut(PAIR_CHUNK))
        .zip(roll.into_par_iter())
        .map(|((((pairs, states), outs), touching), rolling)| PairRows {
            pairs,
            states,
            outs,
            touching,
            rolling,
        });
    // One closure per branch, inlined: the loop without add-ons has no add-on code.
    if cohesive {
        chunks.zip(pc.cohesion.par_chunks_mut(PAIR_CHUNK)).for_each(
            #[inline(always)]
            |(rows, h)| pair_rows(law, inter, packed, rows, Some(h), dt),
        );
    } else {
        chunks.for_each(
            #[inline(always)]
            |rows| pair_rows(law, inter, packed, rows, None, dt),
        );
    }
}

/// One chunk of the pair tables.
struct PairRows<'a> {
    pairs: &'a [(u32, u32)],
    states: &'a mut [ContactState],
    outs: &'a mut [PairLoad],
    touching: &'a mut [bool],
    /// The chunk of the rolling-torque table, `None` without rolling resistance.
    rolling: Option<&'a mut [DVec3]>,
}

/// One chunk of [`pair_forces`]; `cohesion` is the chunk of the side table, `None`
/// without add-ons.
#[inline(always)]
fn pair_rows(
    law: &ContactLaw,
    inter: &Interactions,
    packed: &[Packed],
    rows: PairRows<'_>,
    mut cohesion: Option<&mut [CohesionHistory]>,
    dt: f64,
) {
    let PairRows {
        pairs,
        states,
        outs,
        touching,
        mut rolling,
    } = rows;
    for k in 0..pairs.len() {
        prefetch_row(packed, pairs, states, outs, k + PREFETCH_AHEAD);
        let (i, j) = pairs[k];
        let (st, out, t) = (&mut states[k], &mut outs[k], &mut touching[k]);
        let mut h = cohesion.as_deref_mut().and_then(|c| c.get_mut(k));
        let m = rolling.as_deref_mut().and_then(|r| r.get_mut(k));
        let (a, b) = (&packed[i as usize], &packed[j as usize]);
        *t = match pair_load(law, inter, a, b, st, h.as_deref_mut(), dt) {
            Some((l, torque)) => {
                *out = l;
                if let Some(m) = m {
                    *m = torque;
                }
                true
            }
            None => {
                if *t {
                    forget(st, h);
                    *out = PairLoad::default();
                    if let Some(m) = m {
                        *m = DVec3::ZERO;
                    }
                }
                false
            }
        };
    }
}

/// The pairs of a part that the batched pair stage visits.
enum Visit<'a> {
    /// The near contacts (pair indices; the part's tables start at the index).
    Near(&'a [u32], usize),
    /// Every pair of the part (its tables start at the index), pushing the pair
    /// indices of those within the near gap [m] ([`near::reach2`]) to the list:
    /// the refresh of the near list, in the same pass as the forces.
    Refresh(usize, f64, &'a mut Vec<u32>),
}

impl PairRows<'_> {
    /// The rows before pair `k` and from it on (no rolling table).
    fn split_at(self, k: usize) -> (Self, Self) {
        let (p0, p1) = self.pairs.split_at(k);
        let (s0, s1) = self.states.split_at_mut(k);
        let (o0, o1) = self.outs.split_at_mut(k);
        let (t0, t1) = self.touching.split_at_mut(k);
        let rows = |pairs, states, outs, touching| PairRows {
            pairs,
            states,
            outs,
            touching,
            rolling: None,
        };
        (rows(p0, s0, o0, t0), rows(p1, s1, o1, t1))
    }
}

/// [`pair_rows`] for a law that [`batch`] evaluates (no add-ons, no rolling), over
/// the pairs of the part that `visit` names: the touching contacts go through the
/// law [`batch::LANES`] at a time, and each load is added to its two particles'
/// `sums` instead of being stored.
fn pair_rows_batched(
    law: &ContactLaw,
    inter: &Interactions,
    packed: &[Packed],
    (mut rows, visit): (PairRows<'_>, Visit<'_>),
    sums: &mut [(DVec3, DVec3)],
    dt: f64,
) {
    let mut sums = Scatter::new(sums);
    let mut out = |k: usize, l: PairLoad, rows: &mut PairRows<'_>| {
        sums.add(packed, rows.pairs[k], &l);
    };
    let mut lanes = batch::Batch::default();
    let mut index = [0usize; batch::LANES];
    let mut probes = [Probe::default(); GROUP];
    let ctx = (law, inter, packed, dt);
    let mut pass = (&mut lanes, &mut index, &mut out);
    match visit {
        Visit::Near(near, base) => {
            let key = |m: usize| near[m] as usize - base;
            let mut seen = |_: &Probe| {};
            for start in (0..near.len()).step_by(GROUP) {
                let visits = (start..near.len().min(start + GROUP), near.len());
                let pass = (&mut pass, &mut probes);
                visit_group(visits, &key, &mut rows, pass, ctx, &mut seen);
            }
        }
        Visit::Refresh(base, gap, list) => {
            // Branch-free push: every index is written, the count moves on when near.
            let len = rows.pairs.len();
            list.clear();
            list.resize(len, 0);
            let mut taken = 0;
            let key = |k: usize| k;
            let mut seen = |p: &Probe| {
                list[taken] = (base + p.k) as u32;
                taken += usize::from(p.dist2 < near::reach2(p.sum, gap));
            };
            for start in (0..len).step_by(GROUP) {
                let visits = (start..len.min(start + GROUP), len);
                let pass = (&mut pass, &mut probes);
                visit_group(visits, &key, &mut rows, pass, ctx, &mut seen);
            }
            list.truncate(taken);
        }
    }
    finish_batch(&mut lanes, &index, &mut rows, ctx, &mut out);
    sums.flush();
}

/// The lanes of a batched pass, their pair indices and where finished loads go.
type Pass<'p, F> = (
    &'p mut batch::Batch,
    &'p mut [usize; batch::LANES],
    &'p mut F,
);

/// Pairs whose touching tests a batched pass makes before it pushes any of them:
/// the test (true for 56–67 % of the settle bed's pairs) is then a bit of a mask,
/// not a branch the processor cannot predict; one loop exit per group is.
const GROUP: usize = 64;
const _: () = assert!(GROUP <= u64::BITS as usize, "the touching mask is a u64");

/// The touching test of one pair of a group.
#[derive(Debug, Clone, Copy, Default)]
struct Probe {
    /// Pair index.
    k: usize,
    /// Centre of j minus centre of i [m].
    d: DVec3,
    /// |d|² [m²].
    dist2: f64,
    /// Radii sum [m].
    sum: f64,
}

/// The positions of the set bits of `mask`, lowest first.
fn set_bits(mut mask: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let s = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            s
        })
    })
}

/// Visits the pairs `key(m)` for `m` in `group` (at most [`GROUP`] of the pass's
/// `total` visits; the pair of a later visit is prefetched): tests each for
/// touching, calling `seen` with its probe, then pushes the touching ones to the
/// lanes in pair order (the order of the sums) and forgets the apart ones.
#[inline(always)]
fn visit_group<F: FnMut(usize, PairLoad, &mut PairRows<'_>)>(
    (group, total): (std::ops::Range<usize>, usize),
    key: &impl Fn(usize) -> usize,
    rows: &mut PairRows<'_>,
    (pass, probes): (&mut Pass<'_, F>, &mut [Probe; GROUP]),
    ctx: (&ContactLaw, &Interactions, &[Packed], f64),
    seen: &mut impl FnMut(&Probe),
) {
    let (_, inter, packed, _) = ctx;
    let n = group.len();
    debug_assert!((1..=GROUP).contains(&n));
    let mut touching = 0u64;
    for (s, m) in group.enumerate() {
        let later = m + PREFETCH_AHEAD;
        let ahead = if later < total {
            key(later)
        } else {
            usize::MAX
        };
        prefetch_row(packed, rows.pairs, rows.states, &[], ahead);
        let k = key(m);
        let (i, j) = rows.pairs[k];
        let (a, b) = (&packed[i as usize], &packed[j as usize]);
        let d = b.x - a.x;
        let p = Probe {
            k,
            d,
            dist2: d.length_squared(),
            sum: a.r + b.r,
        };
        seen(&p);
        touching |= u64::from(p.dist2 < p.sum * p.sum) << s;
        probes[s] = p;
    }
    let (lanes, index, out) = pass;
    for s in set_bits(touching) {
        let Probe { k, d, dist2, sum } = probes[s];
        let (i, j) = rows.pairs[k];
        let (a, b) = (&packed[i as usize], &packed[j as usize]);
        let geometry = batch::Geometry {
            d,
            dist2,
            sum,
            dv: a.v - b.v,
            wr: a.w * a.r + b.w * b.r,
        };
        let c = lanes.push(&geometry, &rows.states[k], inter.pair(a.species, b.species));
        index[c] = k;
        if lanes.is_full() {
            finish_batch(lanes, index, rows, ctx, *out);
        }
    }
    for s in set_bits(!touching & (u64::MAX >> (64 - n))) {
        let k = probes[s].k;
        if rows.touching[k] {
            forget(&mut rows.states[k], None);
            rows.outs[k] = PairLoad::default();
        }
        rows.touching[k] = false;
    }
}

/// Per-particle sums filled in contact order. The contacts of one particle as i
/// are consecutive (pairs sorted by (i, j), j > i), so its sum is kept in
/// registers over its row and stored once.
struct Scatter<'a> {
    sums: &'a mut [(DVec3, DVec3)],
    /// The particle whose row is being summed (`usize::MAX`: none).
    row: usize,
    force: DVec3,
    torque: DVec3,
}

impl<'a> Scatter<'a> {
    fn new(sums: &'a mut [(DVec3, DVec3)]) -> Self {
        Self {
            sums,
            row: usize::MAX,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
        }
    }

    /// Adds the load on i of contact (i, j) to both particles, as [`loads_of`]
    /// adds it: −f to j, the lever times each one's own radius to both.
    #[inline(always)]
    fn add(&mut self, packed: &[Packed], (i, j): (u32, u32), l: &PairLoad) {
        let (i, j) = (i as usize, j as usize);
        if i != self.row {
            self.flush();
            (self.row, (self.force, self.torque)) = (i, self.sums[i]);
        }
        self.force += l.force;
        self.torque += l.lever * packed[i].r;
        let s = &mut self.sums[j];
        s.0 -= l.force;
        s.1 += l.lever * packed[j].r;
    }

    /// Stores the sum of the current row.
    fn flush(&mut self) {
        if let Some(s) = self.sums.get_mut(self.row) {
            *s = (self.force, self.torque);
        }
    }
}

/// Evaluates the batch and writes its contacts' histories and loads; a lane the
/// batch leaves to the scalar law goes through [`pair_load`].
fn finish_batch(
    lanes: &mut batch::Batch,
    index: &[usize; batch::LANES],
    rows: &mut PairRows<'_>,
    (law, inter, packed, dt): (&ContactLaw, &Interactions, &[Packed], f64),
    out: &mut impl FnMut(usize, PairLoad, &mut PairRows<'_>),
) {
    lanes.evaluate(law, dt);
    for (c, &k) in index.iter().enumerate().take(lanes.len()) {
        let st = &mut rows.states[k];
        let load = match lanes.finish(c, st) {
            Some((normal, tangential)) => load_of(lanes.normal(c), normal, tangential),
            None => {
                let (i, j) = rows.pairs[k];
                let (a, b) = (&packed[i as usize], &packed[j as usize]);
                pair_load(law, inter, a, b, st, None, dt).map_or(PairLoad::default(), |l| l.0)
            }
        };
        out(k, load, rows);
        rows.touching[k] = true;
    }
    lanes.clear();
}

/// The load on i of a contact with unit normal `n` (i to j), total normal force
/// `normal` (> 0 repulsive) and tangential force `tangential`.
#[inline(always)]
fn load_of(n: DVec3, normal: f64, tangential: DVec3) -> PairLoad {
    PairLoad {
        force: tangential - n * normal,
        lever: n.cross(tangential),
    }
}

/// Kinematics of one sphere–sphere contact; `None` while apart (surface gap ≥ 0),
/// unless a bridge or bond in its add-on history (`cohesion`, present when the
/// law has an add-on) still holds the pair.
#[inline(always)]
fn pair_kinematics(
    a: &Packed,
    b: &Packed,
    st: &ContactState,
    cohesion: Option<&CohesionHistory>,
) -> Option<Kinematics> {
    let d = b.x - a.x;
    let (ri, rj) = (a.r, b.r);
    let dist2 = d.length_squared();
    let sum = ri + rj;
    if dist2 >= sum * sum && !cohesion.is_some_and(|h| is_loaded(st, Some(h))) {
        return None;
    }
    let dist = dist2.sqrt();
    let n = d / dist;
    Some(kinematics(sum - dist, n, a.v, a.w, ri, b.v, b.w, rj))
}

/// Pairs ahead whose history and partner record are prefetched.
const PREFETCH_AHEAD: usize = 8;

/// Asks for the cache lines pair `k` will read (its history, the partner's record)
/// and, when `outs` holds it, the load slot it will write: the history array is
/// read with gaps (apart pairs are skipped), which the hardware prefetcher follows
/// poorly. The batched stage passes no `outs` (its loads go to the sums).
#[inline(always)]
fn prefetch_row(
    packed: &[Packed],
    pairs: &[(u32, u32)],
    states: &[ContactState],
    outs: &[PairLoad],
    k: usize,
) {
    #[cfg(target_arch = "x86_64")]
    if let (Some(st), Some(&(_, j))) = (states.get(k), pairs.get(k)) {
        use std::arch::x86_64::{_MM_HINT_ET0, _MM_HINT_T0, _mm_prefetch};
        let s = (st as *const ContactState).cast::<i8>();
        let b = packed.as_ptr().wrapping_add(j as usize).cast::<i8>();
        // SAFETY: a prefetch is a hint; it never faults and reads nothing
        // architecturally (SSE is part of the x86_64 baseline).
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(s);
            _mm_prefetch::<_MM_HINT_T0>(s.wrapping_add(63));
            _mm_prefetch::<_MM_HINT_T0>(b);
            _mm_prefetch::<_MM_HINT_T0>(b.wrapping_add(63));
        }
        if let Some(out) = outs.get(k) {
            let o = (out as *const PairLoad).cast::<i8>();
            // SAFETY: as above.
            unsafe {
                _mm_prefetch::<_MM_HINT_ET0>(o);
                _mm_prefetch::<_MM_HINT_ET0>(o.wrapping_add(47));
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (packed, pairs, states, outs, k);
}

/// Forgets the whole history of a contact nothing holds any more.
#[inline]
fn forget(st: &mut ContactState, cohesion: Option<&mut CohesionHistory>) {
    st.reset();
    if let Some(h) = cohesion {
        *h = CohesionHistory::default();
    }
}

/// True when a contact carries a load: touching (its history was evaluated), or
/// held apart by a liquid bridge or a bond.
#[inline]
fn is_loaded(st: &ContactState, cohesion: Option<&CohesionHistory>) -> bool {
    st.is_touching() || cohesion.is_some_and(CohesionHistory::holds)
}

impl ForceBuffers {
    /// Forgets the touching flags: call after the pair histories were replaced
    /// outside the stages (they are re-derived at the next evaluation).
    pub(crate) fn invalidate_touching(&mut self) {
        self.touching_build = None;
        self.near.invalidate();
    }
}

/// Re-derives the touching flags from the histories after a neighbour rebuild (or
/// a restored state): a pair touches when its history has been evaluated or a
/// liquid bridge or bond holds it ([`is_loaded`]). The
/// loads of the pairs apart are zeroed, so the gather can sum every slot without
/// a branch (a data-dependent branch there costs more than the zero it skips).
fn refresh_touching(
    pc: &PairContacts,
    builds: u64,
    loads: &mut Vec<PairLoad>,
    touching: &mut Vec<bool>,
    touching_build: &mut Option<u64>,
) {
    let (states, cohesion) = (&pc.states, &pc.cohesion);
    if *touching_build == Some(builds) && touching.len() == states.len() {
        return;
    }
    touching.clear();
    touching.resize(states.len(), false);
    loads.resize(states.len(), PairLoad::default());
    touching
        .par_iter_mut()
        .zip(loads.par_iter_mut())
        .zip(states.par_iter())
        .enumerate()
        .with_min_len(4096)
        .for_each(|(k, ((t, l), s))| {
            *t = is_loaded(s, cohesion.get(k));
            if !*t {
                *l = PairLoad::default();
            }
        });
    *touching_build = Some(builds);
}

/// Contacts per parallel work item.
const PAIR_CHUNK: usize = 512;
/// Particles per parallel work item.
pub(crate) const PARTICLE_CHUNK: usize = 512;

/// The law at one sphere–sphere contact, its load and rolling torque on i; `None`
/// while apart (surface gap ≥ 0), unless a bridge or bond in its add-on history
/// (`cohesion`, present when the law has an add-on) still holds the pair.
#[inline(always)]
fn pair_load(
    law: &ContactLaw,
    inter: &Interactions,
    a: &Packed,
    b: &Packed,
    st: &mut ContactState,
    cohesion: Option<&mut CohesionHistory>,
    dt: f64,
) -> Option<(PairLoad, DVec3)> {
    let kin = pair_kinematics(a, b, st, cohesion.as_deref())?;
    let k = inter.pair(a.species, b.species);
    let f = evaluate(law, k, &kin, st, cohesion, dt);
    Some((
        load_of(kin.normal, f.normal, f.tangential),
        f.rolling_torque,
    ))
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
    let (_, wall) = buf.stages();
    wall_stage(
        &sys.particles,
        &sys.walls,
        &mut sys.wall_contacts,
        wall,
        inter,
        law,
        dt,
    );
}

/// [`wall_forces`] on the parts it needs.
fn wall_stage(
    p: &Particles,
    walls: &[Wall],
    wc: &mut WallContacts,
    buf: WallBuffers<'_>,
    inter: &Interactions,
    law: &ContactLaw,
    dt: f64,
) {
    let cohesive = add_on_table(law, &mut wc.cohesion, wc.keys.len());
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
    buf.loads.resize(keys.len(), WallLoad::default());
    let (states, cohesion) = (&mut wc.states, &mut wc.cohesion);
    let meshes = walls.iter().any(|w| matches!(w.shape, Shape::Mesh { .. }));
    if !meshes && batch::batchable(law) {
        let lanes = WallLanes {
            p,
            packed: buf.packed,
            walls,
            inter,
            law,
            dt,
        };
        let packed = buf.packed;
        let hit = |(i, w, prim): WallKey| {
            let (wall, b) = (&walls[w as usize], &packed[i as usize]);
            wall.active.then(|| wall.hit(prim as usize, b.x, b.r))
        };
        wall_rows_batched(keys, states, &mut *buf.loads, lanes, hit);
        return;
    }
    if !meshes {
        // No mesh, so nothing to de-duplicate: closest point and law in one pass.
        wall_rows(
            keys,
            states,
            cohesion,
            cohesive,
            &mut *buf.loads,
            #[inline(always)]
            |_, (i, w, prim), st, h, out| {
                let iu = i as usize;
                let wall = &walls[w as usize];
                let ri = p.radius[iu];
                let hit = if wall.active {
                    wall.hit(prim as usize, p.position[iu], ri)
                } else {
                    WallHit {
                        overlap: 0.0,
                        normal: DVec3::Z,
                        point: DVec3::ZERO,
                        feature: Feature::Face,
                    }
                };
                *out = wall_load(law, inter, st, h, &hit, wall, p, iu, w, dt);
            },
        );
        return;
    }
    buf.hits
        .par_iter_mut()
        .zip(keys.par_iter())
        .with_min_len(256)
        .for_each(|(h, &(i, w, prim))| {
            *h = walls[w as usize].hit(prim as usize, p.position[i as usize], p.radius[i as usize]);
        });
    let hits = &*buf.hits;
    buf.skip
        .par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .for_each(|(k, s)| *s = mesh_duplicate(k, keys, hits, walls, p));
    let skip = &*buf.skip;
    wall_rows(
        keys,
        states,
        cohesion,
        cohesive,
        &mut *buf.loads,
        #[inline(always)]
        |k, (i, w, _), st, h, out| {
            if skip[k] {
                if st.is_touching() {
                    forget(st, h);
                }
                *out = WallLoad::default();
                return;
            }
            let iu = i as usize;
            *out = wall_load(
                law,
                inter,
                st,
                h,
                &hits[k],
                &walls[w as usize],
                p,
                iu,
                w,
                dt,
            );
        },
    );
}

/// True when wall contact `k` must be skipped: its wall is inactive, or it is an
/// edge/vertex contact of a mesh that a face of the same mesh touches, or that an
/// earlier edge/vertex contact with the same closest point already counts.
fn mesh_duplicate(
    k: usize,
    keys: &[WallKey],
    hits: &[WallHit],
    walls: &[Wall],
    p: &Particles,
) -> bool {
    let (i, w, _) = keys[k];
    let wall = &walls[w as usize];
    if !wall.active {
        return true;
    }
    if !matches!(wall.shape, Shape::Mesh { .. })
        || hits[k].overlap <= 0.0
        || hits[k].feature == Feature::Face
    {
        return false;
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
            && (o.feature == Feature::Face || (m < k && (o.point - hits[k].point).length() < tol))
        {
            return true;
        }
        m += 1;
    }
    false
}

/// Runs `f(k, key, state, add-on history, load)` over every wall contact in
/// parallel; the add-on side table is passed only when the law has an add-on (`on`).
fn wall_rows<F>(
    keys: &[WallKey],
    states: &mut [ContactState],
    cohesion: &mut [CohesionHistory],
    on: bool,
    outs: &mut [WallLoad],
    f: F,
) where
    F: Fn(usize, WallKey, &mut ContactState, Option<&mut CohesionHistory>, &mut WallLoad)
        + Sync
        + Send,
{
    // `f` is inlined into both loops (`#[inline(always)]` at the call sites), so
    // the loop without add-ons has no add-on code.
    let rows = states.par_iter_mut().zip(outs.par_iter_mut()).zip(keys);
    if on {
        rows.zip(cohesion.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .for_each(|(k, (((st, out), &key), h))| f(k, key, st, Some(h), out));
    } else {
        rows.enumerate()
            .with_min_len(256)
            .for_each(|(k, ((st, out), &key))| f(k, key, st, None, out));
    }
}

/// What the batched wall stage reads besides the contact tables.
#[derive(Clone, Copy)]
struct WallLanes<'a> {
    p: &'a Particles,
    /// The particle records of the step ([`pack`]).
    packed: &'a [Packed],
    walls: &'a [Wall],
    inter: &'a Interactions,
    law: &'a ContactLaw,
    dt: f64,
}

/// The wall stage for a law that [`batch`] evaluates, in runs of [`WALL_CHUNK`]
/// keys: `hit(key)` is the closest point of a contact (`None`: skipped), and
/// the touching contacts go through the law [`batch::LANES`] at a time, with the
/// same bits as [`wall_load`].
fn wall_rows_batched(
    keys: &[WallKey],
    states: &mut [ContactState],
    outs: &mut [WallLoad],
    lanes: WallLanes<'_>,
    hit: impl Fn(WallKey) -> Option<WallHit> + Sync,
) {
    let WallLanes { packed, inter, .. } = lanes;
    keys.par_chunks(WALL_CHUNK)
        .zip(states.par_chunks_mut(WALL_CHUNK))
        .zip(outs.par_chunks_mut(WALL_CHUNK))
        .for_each(|((keys, states), outs)| {
            let mut batch = batch::Batch::default();
            let none = WallHit {
                overlap: 0.0,
                normal: DVec3::Z,
                point: DVec3::ZERO,
                feature: Feature::Face,
            };
            let mut held = [(0usize, none); batch::LANES];
            for (k, &key) in keys.iter().enumerate() {
                prefetch_particle(packed, keys.get(k + PREFETCH_AHEAD));
                let (i, w, _) = key;
                let (b, st) = (&packed[i as usize], &mut states[k]);
                match hit(key).filter(|h| h.overlap > 0.0) {
                    Some(h) => {
                        let g = batch::WallGeometry {
                            overlap: h.overlap,
                            normal: h.normal,
                            dv: b.v - lanes.walls[w as usize].velocity,
                            // The scalar path's R_i ω_i + R_j ω_j with the wall's 0.
                            wr: b.w * b.r + DVec3::ZERO * 0.0,
                        };
                        let lane = batch.push_wall(&g, st, inter.wall(w, b.species));
                        held[lane] = (k, h);
                        if batch.is_full() {
                            finish_wall_batch(&mut batch, &held, (keys, states, outs), lanes);
                        }
                    }
                    None => {
                        if st.is_touching() {
                            forget(st, None);
                        }
                        outs[k] = WallLoad::default();
                    }
                }
            }
            finish_wall_batch(&mut batch, &held, (keys, states, outs), lanes);
        });
}

/// Evaluates a batch of wall contacts (`held`: key index in the run, closest point) and
/// writes their histories and loads; a lane the batch leaves to the scalar law
/// goes through [`wall_load`].
fn finish_wall_batch(
    batch: &mut batch::Batch,
    held: &[(usize, WallHit); batch::LANES],
    (keys, states, outs): (&[WallKey], &mut [ContactState], &mut [WallLoad]),
    lanes: WallLanes<'_>,
) {
    let WallLanes {
        p,
        packed,
        walls,
        inter,
        law,
        dt,
    } = lanes;
    batch.evaluate(law, dt);
    for (c, (k, h)) in held.iter().enumerate().take(batch.len()) {
        let (k, n) = (*k, h.normal);
        let (i, w, _) = keys[k];
        let (iu, st) = (i as usize, &mut states[k]);
        outs[k] = match batch.finish(c, st) {
            // The scalar path's load: no rolling torque, so + 0.
            Some((normal, tangential)) => WallLoad {
                force: tangential - n * normal,
                torque: n.cross(tangential) * packed[iu].r + DVec3::ZERO,
                touching: true,
            },
            None => wall_load(law, inter, st, None, h, &walls[w as usize], p, iu, w, dt),
        };
    }
    batch.clear();
}

/// Asks for the record of the particle of wall contact `key` (keys are sorted by
/// particle, so the records are read in order, with gaps).
#[inline(always)]
fn prefetch_particle(packed: &[Packed], key: Option<&WallKey>) {
    #[cfg(target_arch = "x86_64")]
    if let Some(&(i, _, _)) = key {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let b = packed.as_ptr().wrapping_add(i as usize).cast::<i8>();
        // SAFETY: a prefetch is a hint; it never faults and reads nothing
        // architecturally (SSE is part of the x86_64 baseline).
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(b);
            _mm_prefetch::<_MM_HINT_T0>(b.wrapping_add(63));
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (packed, key);
}

/// Wall contacts per parallel work item of the batched wall stage.
const WALL_CHUNK: usize = 256;

/// The law at one sphere–wall contact (no force while apart, unless a bridge in
/// its add-on history `cohesion` still holds it).
#[inline]
#[allow(clippy::too_many_arguments)]
fn wall_load(
    law: &ContactLaw,
    inter: &Interactions,
    st: &mut ContactState,
    cohesion: Option<&mut CohesionHistory>,
    h: &WallHit,
    wall: &Wall,
    p: &Particles,
    iu: usize,
    w: u32,
    dt: f64,
) -> WallLoad {
    if h.overlap <= 0.0 && !cohesion.as_deref().is_some_and(|c| is_loaded(st, Some(c))) {
        if st.is_touching() {
            forget(st, cohesion);
        }
        return WallLoad::default();
    }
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
    let f = evaluate(law, inter.wall(w, p.species[iu]), &kin, st, cohesion, dt);
    WallLoad {
        force: f.tangential - h.normal * f.normal,
        torque: h.normal.cross(f.tangential) * ri + f.rolling_torque,
        touching: h.overlap > 0.0,
    }
}

/// Gathers forces and torques per particle (gravity included) in a fixed order,
/// and sums the force on each wall in key order.
pub fn gather(sys: &mut System, adj: &Adjacency, buf: &mut ForceBuffers) {
    gather_impl(sys, adj, buf, None);
}

/// [`gather`] fused with the second half kick of velocity Verlet
/// ([`super::integrate::kick`]): the same sums and the same updates, one pass.
pub fn gather_kick(sys: &mut System, adj: &Adjacency, buf: &mut ForceBuffers, dt: f64) {
    gather_impl(sys, adj, buf, Some(0.5 * dt));
}

/// Sum of the loads of particle `i` (radius `r`): gravity, then its pair contacts
/// in increasing contact index (those where it is j, then the contiguous range
/// where it is i), then its wall contacts by key. `rolling` is the rolling-torque
/// table, empty without rolling resistance.
#[inline]
fn loads_of(
    i: usize,
    (weight, r): (DVec3, f64),
    adj: &Adjacency,
    (pair, rolling): (&[PairLoad], &[DVec3]),
    wall: &[WallLoad],
) -> (DVec3, DVec3) {
    let (fs, ts) = pair_sums(i, (weight, r), adj, (pair, rolling));
    wall_sums(i, (fs, ts), adj, wall)
}

/// Weight plus the pair loads on particle `i`, and their torques ([`loads_of`]).
#[inline(always)]
fn pair_sums(
    i: usize,
    (weight, r): (DVec3, f64),
    adj: &Adjacency,
    (pair, rolling): (&[PairLoad], &[DVec3]),
) -> (DVec3, DVec3) {
    let mut fs = weight;
    let mut ts = DVec3::ZERO;
    let as_j = &adj.entries[adj.start[i] as usize..adj.start[i + 1] as usize];
    let as_i = adj.pair_start[i] as usize..adj.pair_start[i + 1] as usize;
    if rolling.is_empty() {
        for &k in as_j {
            let l = &pair[k as usize];
            fs -= l.force;
            ts += l.lever * r;
        }
        for l in &pair[as_i] {
            fs += l.force;
            ts += l.lever * r;
        }
    } else {
        for &k in as_j {
            let l = &pair[k as usize];
            fs -= l.force;
            ts += l.lever * r - rolling[k as usize];
        }
        for (l, m) in pair[as_i.clone()].iter().zip(&rolling[as_i]) {
            fs += l.force;
            ts += l.lever * r + *m;
        }
    }
    (fs, ts)
}

/// `(fs, ts)` plus the wall loads on particle `i`, by key.
#[inline(always)]
fn wall_sums(
    i: usize,
    (mut fs, mut ts): (DVec3, DVec3),
    adj: &Adjacency,
    wall: &[WallLoad],
) -> (DVec3, DVec3) {
    for l in &wall[adj.wall_start[i] as usize..adj.wall_start[i + 1] as usize] {
        fs += l.force;
        ts += l.torque;
    }
    (fs, ts)
}

/// One chunk of particles in the gather: the loads it stores, the velocities it
/// kicks, and the masses and radii it reads.
struct GatherRows<'a> {
    f: &'a mut [DVec3],
    t: &'a mut [DVec3],
    v: &'a mut [DVec3],
    w: &'a mut [DVec3],
    m: &'a [f64],
    r: &'a [f64],
}

impl GatherRows<'_> {
    /// Stores the new loads `(fs, ts)` [N, N·m] of row `k` and, with `half_dt`,
    /// gives it velocity Verlet's second half kick ([`super::integrate::kick`]).
    #[inline(always)]
    fn store_and_kick(&mut self, k: usize, (fs, ts): (DVec3, DVec3), half_dt: Option<f64>) {
        let (m, r) = (self.m[k], self.r[k]);
        self.f[k] = fs;
        self.t[k] = ts;
        if let Some(h) = half_dt {
            self.v[k] += fs * (h / m);
            self.w[k] += ts * (h / (0.4 * m * r * r));
        }
    }
}

fn gather_impl(sys: &mut System, adj: &Adjacency, buf: &mut ForceBuffers, half_dt: Option<f64>) {
    let g = sys.setup.gravity;
    let Particles {
        velocity,
        angular_velocity,
        force,
        torque,
        radius,
        mass,
        ..
    } = &mut sys.particles;
    let ForceBuffers {
        pair,
        rolling,
        wall,
        sums,
        hi,
        hi_base,
        sums_zero,
        scattered,
        ..
    } = buf;
    let (pair, wall) = ((&pair[..], &rolling[..]), &wall[..]);
    let (mass, radius) = (&*mass, &*radius);
    const C: usize = PARTICLE_CHUNK;
    let rows = force
        .par_chunks_mut(C)
        .zip(torque.par_chunks_mut(C))
        .zip(velocity.par_chunks_mut(C))
        .zip(angular_velocity.par_chunks_mut(C))
        .zip(mass.par_chunks(C).zip(radius.par_chunks(C)))
        .map(|((((f, t), v), w), (m, r))| GatherRows { f, t, v, w, m, r })
        .enumerate();
    if *scattered {
        // A batched pair stage already summed the pair loads, in two parts: weight,
        // then part A's sum, then part B's; each slot read is zeroed for the next.
        let base = *hi_base;
        let parts = sums.par_chunks_mut(C).zip(hi.par_chunks_mut(C));
        rows.zip(parts).for_each(|((c, mut rows), (sa, sb))| {
            for k in 0..rows.f.len() {
                let i = c * C + k;
                let (mut fs, mut ts) = (g * rows.m[k] + sa[k].0, sa[k].1);
                sa[k] = (DVec3::ZERO, DVec3::ZERO);
                if i >= base {
                    (fs, ts) = (fs + sb[k].0, ts + sb[k].1);
                    sb[k] = (DVec3::ZERO, DVec3::ZERO);
                }
                rows.store_and_kick(k, wall_sums(i, (fs, ts), adj, wall), half_dt);
            }
        });
        *sums_zero = true;
    } else {
        rows.for_each(|(c, mut rows)| {
            for k in 0..rows.f.len() {
                let i = c * C + k;
                let weight = g * rows.m[k];
                let loads = loads_of(i, (weight, rows.r[k]), adj, pair, wall);
                rows.store_and_kick(k, loads, half_dt);
            }
        });
    }
    for w in sys.walls.iter_mut() {
        w.force = DVec3::ZERO;
    }
    for (k, &(_, w, _)) in sys.wall_contacts.keys.iter().enumerate() {
        sys.walls[w as usize].force -= wall[k].force;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bulk::Solver;
    use crate::contact::TangentialSpring;
    use crate::protocol::settle::{self, SettleCase};

    /// 1728 spheres of the settle case after 1500 steps (a bed still settling in a
    /// box of five planes), with the LIGGGHTS twin's spring (a batchable law).
    fn settled_box() -> Solver {
        let case = SettleCase {
            n_side: 12,
            spring: TangentialSpring::TotalDisplacement,
            ..SettleCase::default()
        };
        let mut s = Solver::new(settle::system(&case));
        s.run(1500).unwrap();
        s
    }

    /// The batched wall stage gives the loads and histories of the scalar
    /// [`wall_load`], key by key, for a settled bed in a box of planes.
    #[test]
    fn the_batched_wall_stage_gives_the_bits_of_the_scalar_law() {
        let mut s = settled_box();
        let (sys, buf) = (&mut s.system, &mut s.buffers);
        let (inter, law, dt) = (
            Interactions::new(sys),
            sys.setup.wall_law,
            sys.setup.time_step_s,
        );
        assert!(batch::batchable(&law));
        pack(sys, buf);
        let before = sys.wall_contacts.states.clone();
        wall_forces(sys, &inter, &law, buf);
        let (p, wc) = (&sys.particles, &sys.wall_contacts);
        let mut touching = 0;
        for (k, &(i, w, prim)) in wc.keys.iter().enumerate() {
            let (iu, wall) = (i as usize, &sys.walls[w as usize]);
            let hit = wall.hit(prim as usize, p.position[iu], p.radius[iu]);
            let mut st = before[k];
            let want = wall_load(&law, &inter, &mut st, None, &hit, wall, p, iu, w, dt);
            assert_eq!(buf.wall[k], want, "load of wall contact {k}");
            assert_eq!(wc.states[k], st, "history of wall contact {k}");
            touching += usize::from(want.touching);
        }
        assert!(
            touching > 100 && touching < wc.keys.len(),
            "{touching} of {}",
            wc.keys.len()
        );
    }

    /// The two parts of the batched pair stage add every pair load once to each of
    /// its particles: the gathered forces and torques match, to round-off, the
    /// ordered gather of the loads the scalar law gives pair by pair; the second
    /// part loads particles that the first part loads too; the gather leaves the
    /// sums zero for the next step.
    #[test]
    fn the_two_parts_sum_each_pair_load_once() {
        let mut s = settled_box();
        let (sys, buf, adj) = (&mut s.system, &mut s.buffers, &s.adjacency);
        let inter = Interactions::new(sys);
        let (pl, wl, dt) = (
            sys.setup.particle_law,
            sys.setup.wall_law,
            sys.setup.time_step_s,
        );
        pack(sys, buf);
        let mut states = sys.pair_contacts.states.clone();
        pair_forces(sys, &inter, &pl, buf);
        assert!(buf.scattered);
        let (n, base) = (sys.particles.len(), buf.hi_base);
        assert!(
            base > 0 && base < n,
            "second part from particle {base} of {n}"
        );
        let shared = (base..n).filter(|&i| buf.sums[i].0 != DVec3::ZERO).count();
        assert!(shared > 100, "{shared} particles loaded by both parts");
        wall_forces(sys, &inter, &wl, buf);
        gather(sys, adj, buf);
        let zero = (DVec3::ZERO, DVec3::ZERO);
        assert!(buf.sums_zero && buf.sums.iter().chain(&buf.hi).all(|s| *s == zero));
        let parts = (sys.particles.force.clone(), sys.particles.torque.clone());
        for (k, &(i, j)) in sys.pair_contacts.pairs.iter().enumerate() {
            let (a, b) = (&buf.packed[i as usize], &buf.packed[j as usize]);
            let load = pair_load(&pl, &inter, a, b, &mut states[k], None, dt);
            buf.pair[k] = load.map_or(PairLoad::default(), |l| l.0);
        }
        buf.scattered = false;
        gather(sys, adj, buf);
        let p = &sys.particles;
        let weight = p.mass.iter().fold(0.0f64, |m, &x| m.max(x)) * 9.81;
        for i in 0..n {
            let (df, dt) = (parts.0[i] - p.force[i], parts.1[i] - p.torque[i]);
            assert!(df.length() < 1e-9 * weight, "force on {i}: {df}");
            assert!(
                dt.length() < 1e-9 * weight * p.radius[i],
                "torque on {i}: {dt}"
            );
        }
        let g = sys.setup.gravity;
        let held = p.force.iter().zip(&p.mass);
        let held = held.filter(|&(f, &m)| (*f - g * m).length() > 0.5 * (g * m).length());
        assert!(held.count() > n / 2, "contacts must carry the bed");
    }

    #[test]
    fn set_bits_lists_the_mask_lowest_first() {
        let bits = |m: u64| set_bits(m).collect::<Vec<_>>();
        assert_eq!(bits(0), Vec::<usize>::new());
        assert_eq!(bits(0b1010_0001), vec![0, 5, 7]);
        assert_eq!(bits(1 << 63), vec![63]);
        assert_eq!(bits(u64::MAX), (0..64).collect::<Vec<_>>());
        // The apart mask of a last group of n < 64 visits keeps bits 0..n only.
        assert_eq!(bits(!0b101 & (u64::MAX >> (64 - 3))), vec![1]);
    }

    /// The near list taken in the pass of the pair stage (its two parts, on one
    /// thread and on two) is the reference filter's, and every pair it leaves out
    /// is apart with no load.
    #[test]
    fn the_fused_refresh_takes_the_reference_near_list() {
        let mut s = settled_box();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (sys, buf) = (&mut s.system, &mut s.buffers);
            let (inter, law) = (Interactions::new(sys), sys.setup.particle_law);
            pack(sys, buf);
            buf.near.invalidate();
            pool.install(|| pair_forces(sys, &inter, &law, buf));
            let gap = buf.near.gap_m(sys.setup.skin_m);
            let mut reference = NearList::default();
            let pairs = &sys.pair_contacts.pairs;
            reference.refresh(pairs, &buf.packed, sys.builds, gap);
            let (fused, filtered) = (&buf.near.contacts, &reference.contacts);
            let (a, b) = (fused.len(), filtered.len());
            assert!(
                fused == filtered,
                "{threads} threads: {a} near pairs against {b}"
            );
            let (near, all) = (reference.contacts.len(), pairs.len());
            assert!(
                all > 2 * PAIR_CHUNK && near > 0 && near < all,
                "{near} of {all}"
            );
            let mut kept = reference.contacts.iter().peekable();
            for k in 0..all {
                if kept.next_if_eq(&&(k as u32)).is_none() {
                    assert!(!buf.touching[k] && !sys.pair_contacts.states[k].is_touching());
                    assert_eq!(buf.pair[k], PairLoad::default());
                }
            }
        }
    }
}
