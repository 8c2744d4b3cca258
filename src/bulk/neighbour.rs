//! Neighbour search: a cell list with a Verlet skin (Allen & Tildesley, *Computer
//! Simulation of Liquids*, 2nd ed., §5.3). Pairs are kept while the surface gap is
//! below the skin; the list is rebuilt when 2·max particle displacement + max wall
//! displacement since the last build exceeds the skin, so no contact is missed.
//!
//! Pairs come out sorted (i < j, lexicographic) and histories are carried over by a
//! merge of the old and new sorted lists, so they survive rebuilds and any pair
//! reordering. All of it is independent of the thread count.

use glam::DVec3;
use rayon::prelude::*;

use super::state::{System, WallKey, fit_cohesion};
use crate::contact::CohesionHistory;

/// Per-particle adjacency of the contact lists (compressed rows), rebuilt with the
/// neighbour list. The pairs are sorted by (i, j), so the contacts where a particle
/// is i are one contiguous range of contact indices (`pair_start`), and every contact
/// where it is j comes before that range: a particle's contacts in increasing index
/// are its `entries` row followed by its `pair_start` range.
#[derive(Debug, Clone, Default)]
pub struct Adjacency {
    /// Row starts of `entries`, len = N + 1.
    pub start: Vec<u32>,
    /// Indices of the pair contacts where the particle is j, increasing in each row.
    pub entries: Vec<u32>,
    /// First pair-contact index whose i is the particle, len = N + 1.
    pub pair_start: Vec<u32>,
    /// Row starts of the wall contacts of each particle (keys are sorted by particle).
    pub wall_start: Vec<u32>,
}

/// True when the neighbour lists must be rebuilt.
pub fn needs_rebuild(sys: &System) -> bool {
    let n = sys.particles.len();
    if sys.positions_at_build.len() != n {
        return true;
    }
    let max_p2 = sys
        .particles
        .position
        .par_iter()
        .zip(sys.positions_at_build.par_iter())
        .map(|(a, b)| (*a - *b).length_squared())
        .reduce(|| 0.0, f64::max);
    needs_rebuild_after(sys, max_p2)
}

/// [`needs_rebuild`] with the largest squared particle displacement since the last
/// build already known (the time step computes it in its first half kick).
pub fn needs_rebuild_after(sys: &System, max_displacement2: f64) -> bool {
    if sys.positions_at_build.len() != sys.particles.len()
        || sys.wall_offsets_at_build.len() != sys.walls.len()
    {
        return true;
    }
    let max_p = max_displacement2.sqrt();
    let max_w = sys
        .walls
        .iter()
        .zip(&sys.wall_offsets_at_build)
        .map(|(w, o)| (w.offset - *o).length())
        .fold(0.0, f64::max);
    2.0 * max_p + max_w > sys.setup.skin_m
}

/// Rebuilds pair and wall-contact lists, carrying histories over, and the adjacency.
/// Pairs inside one rigid clump are left out ([`super::clump`]).
///
/// A cohesive law loads pairs up to a surface gap of its reach
/// ([`crate::contact::ContactLaw::reach`]: capillary rupture distance, bond
/// stretch), so the lists keep pairs up to skin + reach: a pair left out had a gap
/// ≥ skin + reach at the build and cannot come within the reach before the next
/// build (the rebuild rule, on the skin alone, is unchanged). Without add-ons the
/// reach is 0 and the lists are exactly those of the skin.
pub fn rebuild(sys: &mut System, adj: &mut Adjacency) {
    let skin = sys.setup.skin_m;
    let pair_cut = skin + sys.setup.particle_law.reach();
    let mut new_pairs = pairs(&sys.particles.position, &sys.particles.radius, pair_cut);
    sys.clumps.drop_internal_pairs(&mut new_pairs);
    let pc = &mut sys.pair_contacts;
    pc.states = carry_over(&pc.pairs, &pc.states, &new_pairs);
    let on = sys.setup.particle_law.is_cohesive();
    pc.cohesion = carry_cohesion(&pc.pairs, &mut pc.cohesion, &new_pairs, on);
    pc.pairs = new_pairs;

    let new_keys = wall_candidates(sys, skin + sys.setup.wall_law.reach());
    let wc = &mut sys.wall_contacts;
    wc.states = carry_over(&wc.keys, &wc.states, &new_keys);
    let on = sys.setup.wall_law.is_cohesive();
    wc.cohesion = carry_cohesion(&wc.keys, &mut wc.cohesion, &new_keys, on);
    wc.keys = new_keys;

    sys.positions_at_build.clone_from(&sys.particles.position);
    sys.wall_offsets_at_build = sys.walls.iter().map(|w| w.offset).collect();
    sys.builds += 1;
    build_adjacency(sys, adj);
}

/// The add-on side table for `new` keys, carried over like the contact histories
/// when the law has an add-on (`on`), else empty: a run without add-ons keeps no
/// add-on history. A table that does not match the old keys (the law was just
/// switched on) starts fresh.
fn carry_cohesion<K: Ord + Copy + Send + Sync>(
    old: &[K],
    old_cohesion: &mut Vec<CohesionHistory>,
    new: &[K],
    on: bool,
) -> Vec<CohesionHistory> {
    if !on {
        return Vec::new();
    }
    fit_cohesion(old_cohesion, old.len());
    carry_over(old, old_cohesion, new)
}

/// States for `new` keys: the old state where the key existed, else a fresh one.
/// Both key lists are sorted: each chunk of `new` finds its start in `old` by a
/// binary search and merges from there (the same result for any split).
fn carry_over<K: Ord + Copy + Send + Sync, S: Copy + Default + Send + Sync>(
    old: &[K],
    old_states: &[S],
    new: &[K],
) -> Vec<S> {
    let mut out = vec![S::default(); new.len()];
    out.par_chunks_mut(4096)
        .zip(new.par_chunks(4096))
        .for_each(|(out, new)| {
            let Some(first) = new.first() else {
                return;
            };
            let mut o = old.partition_point(|k| k < first);
            for (s, k) in out.iter_mut().zip(new) {
                while o < old.len() && old[o] < *k {
                    o += 1;
                }
                if o < old.len() && old[o] == *k {
                    *s = old_states[o];
                }
            }
        });
    out
}

/// Sorted pairs (i < j) with surface gap < skin, by a cell list.
pub fn pairs(x: &[DVec3], r: &[f64], skin: f64) -> Vec<(u32, u32)> {
    let n = x.len();
    if n < 2 {
        return Vec::new();
    }
    let r_max = r.iter().cloned().fold(0.0, f64::max);
    let (lo, hi) = x.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(l, h), p| (l.min(*p), h.max(*p)),
    );
    let extent = hi - lo;
    let mut cell = 2.0 * r_max + skin;
    // Cap the grid at ~8 cells per particle (a particle far away must not blow it up).
    let max_cells = (8 * n + 1000) as f64;
    while ((extent.x / cell).floor() + 1.0)
        * ((extent.y / cell).floor() + 1.0)
        * ((extent.z / cell).floor() + 1.0)
        > max_cells
    {
        cell *= 1.5;
    }
    let dims = [
        (extent.x / cell) as usize + 1,
        (extent.y / cell) as usize + 1,
        (extent.z / cell) as usize + 1,
    ];
    let coord = |p: DVec3| {
        let q = (p - lo) / cell;
        [
            (q.x as usize).min(dims[0] - 1),
            (q.y as usize).min(dims[1] - 1),
            (q.z as usize).min(dims[2] - 1),
        ]
    };
    let index = |c: [usize; 3]| (c[2] * dims[1] + c[1]) * dims[0] + c[0];
    let ncell = dims[0] * dims[1] * dims[2];
    // Counting sort of particles by cell (ids ascending inside a cell).
    let cells: Vec<usize> = x.iter().map(|p| index(coord(*p))).collect();
    let mut start = vec![0u32; ncell + 1];
    for &c in &cells {
        start[c + 1] += 1;
    }
    for c in 0..ncell {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut members = vec![0u32; n];
    for (i, &c) in cells.iter().enumerate() {
        members[fill[c] as usize] = i as u32;
        fill[c] += 1;
    }
    // Chunks of consecutive i; concatenating the chunks in order keeps the list sorted
    // whatever the split.
    let ids: Vec<u32> = (0..n as u32).collect();
    let chunks: Vec<Vec<(u32, u32)>> = ids
        .par_chunks(512)
        .map(|chunk| {
            let mut out = Vec::with_capacity(chunk.len() * 8);
            let mut js: Vec<u32> = Vec::with_capacity(64);
            for &iu in chunk {
                let i = iu as usize;
                let (xi, ri) = (x[i], r[i]);
                let c = coord(xi);
                js.clear();
                let (z0, z1) = (c[2].saturating_sub(1), (c[2] + 1).min(dims[2] - 1));
                let (y0, y1) = (c[1].saturating_sub(1), (c[1] + 1).min(dims[1] - 1));
                let (x0, x1) = (c[0].saturating_sub(1), (c[0] + 1).min(dims[0] - 1));
                for cz in z0..=z1 {
                    for cy in y0..=y1 {
                        // Cells (x0..=x1, cy, cz) are contiguous in the cell index.
                        let (k0, k1) = (index([x0, cy, cz]), index([x1, cy, cz]));
                        for &j in &members[start[k0] as usize..start[k1 + 1] as usize] {
                            if j > iu {
                                let ju = j as usize;
                                let cut = ri + r[ju] + skin;
                                if (x[ju] - xi).length_squared() < cut * cut {
                                    js.push(j);
                                }
                            }
                        }
                    }
                }
                js.sort_unstable();
                out.extend(js.iter().map(|&j| (iu, j)));
            }
            out
        })
        .collect();
    chunks.concat()
}

/// Sorted (particle, wall, primitive) keys of active walls within the skin.
fn wall_candidates(sys: &System, skin: f64) -> Vec<WallKey> {
    let p = &sys.particles;
    let walls = &sys.walls;
    let ids: Vec<u32> = (0..p.len() as u32).collect();
    let per: Vec<Vec<WallKey>> = ids
        .par_chunks(512)
        .map(|chunk| {
            let mut keys = Vec::new();
            for &i in chunk {
                let iu = i as usize;
                for (w, wall) in walls.iter().enumerate() {
                    if !wall.active {
                        continue;
                    }
                    for prim in 0..wall.primitives() {
                        if wall.near(prim, p.position[iu], p.radius[iu], skin) {
                            keys.push((i, w as u32, prim as u32));
                        }
                    }
                }
            }
            keys
        })
        .collect();
    per.concat()
}

/// Row starts of a sorted-by-owner list: `start[p]..start[p + 1]` are the items of `p`.
fn row_starts(n: usize, owners: impl Iterator<Item = u32>, start: &mut Vec<u32>) {
    start.clear();
    start.resize(n + 1, 0);
    for o in owners {
        start[o as usize + 1] += 1;
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
}

fn build_adjacency(sys: &System, adj: &mut Adjacency) {
    let n = sys.particles.len();
    let pairs = &sys.pair_contacts.pairs;
    row_starts(n, pairs.iter().map(|p| p.1), &mut adj.start);
    let mut fill: Vec<u32> = adj.start[..n].to_vec();
    adj.entries.clear();
    adj.entries.resize(pairs.len(), 0);
    for (k, &(_, j)) in pairs.iter().enumerate() {
        adj.entries[fill[j as usize] as usize] = k as u32;
        fill[j as usize] += 1;
    }
    row_starts(n, pairs.iter().map(|p| p.0), &mut adj.pair_start);
    row_starts(
        n,
        sys.wall_contacts.keys.iter().map(|k| k.0),
        &mut adj.wall_start,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_on_history_follows_its_pair_across_a_rebuild_and_only_when_on() {
        let bridge = CohesionHistory {
            bridge: true,
            ..Default::default()
        };
        let bond = CohesionHistory {
            bond: true,
            bond_overlap0_m: -3e-6,
            ..Default::default()
        };
        let old = [(0u32, 2u32), (1, 3)];
        // New pairs before, between and after the old ones: the entries move with them.
        let new = [(0u32, 1u32), (0, 2), (1, 2), (1, 3), (2, 3)];
        let fresh = CohesionHistory::default();
        let got = carry_cohesion(&old, &mut vec![bridge, bond], &new, true);
        assert_eq!(got, vec![fresh, bridge, fresh, bond, fresh]);
        // Off: no side table at all.
        assert!(carry_cohesion(&old, &mut vec![bridge, bond], &new, false).is_empty());
        // Just switched on (no table yet): one fresh entry per pair.
        assert_eq!(
            carry_cohesion(&old, &mut Vec::new(), &new, true),
            vec![fresh; 5]
        );
    }

    #[test]
    fn cell_list_matches_brute_force() {
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let x: Vec<DVec3> = (0..300)
            .map(|_| DVec3::new(rnd(), rnd(), rnd()) * 0.05)
            .collect();
        let r: Vec<f64> = (0..300)
            .map(|k| if k % 3 == 0 { 0.0025 } else { 0.0015 })
            .collect();
        let got = pairs(&x, &r, 0.001);
        let mut want = Vec::new();
        for i in 0..300 {
            for j in i + 1..300 {
                let c = r[i] + r[j] + 0.001;
                if (x[j] - x[i]).length_squared() < c * c {
                    want.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(got, want);
    }
}
