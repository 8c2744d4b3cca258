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
use crate::contact::{CohesionHistory, ContactState};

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
    /// The pair list and histories of the build before the last, kept as the next
    /// build's output buffers: a rebuild then writes into memory it already owns
    /// instead of faulting in fresh pages (several MB per build on a dense bed).
    recycled: (Vec<(u32, u32)>, Vec<ContactState>),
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
    let (mut new_pairs, mut new_states) = std::mem::take(&mut adj.recycled);
    pairs_into(
        &sys.particles.position,
        &sys.particles.radius,
        pair_cut,
        &mut new_pairs,
    );
    sys.clumps.drop_internal_pairs(&mut new_pairs);
    let pc = &mut sys.pair_contacts;
    carry_over_into(&pc.pairs, &pc.states, &new_pairs, &mut new_states);
    let on = sys.setup.particle_law.is_cohesive();
    pc.cohesion = carry_cohesion(&pc.pairs, &mut pc.cohesion, &new_pairs, on);
    adj.recycled = (
        std::mem::replace(&mut pc.pairs, new_pairs),
        std::mem::replace(&mut pc.states, new_states),
    );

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
    let mut out = Vec::new();
    carry_over_into(old, old_states, new, &mut out);
    out
}

/// [`carry_over`] into `out` (its old contents are dropped, its memory reused).
fn carry_over_into<K: Ord + Copy + Send + Sync, S: Copy + Default + Send + Sync>(
    old: &[K],
    old_states: &[S],
    new: &[K],
    out: &mut Vec<S>,
) {
    out.clear();
    out.resize(new.len(), S::default());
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
}

/// Sorted pairs (i < j) with surface gap < skin, by a cell list.
pub fn pairs(x: &[DVec3], r: &[f64], skin: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    pairs_into(x, r, skin, &mut out);
    out
}

/// The cell grid of a build: cubic cells of side `cell` from `lo`, `dims` of them.
struct Grid {
    lo: DVec3,
    cell: f64,
    dims: [usize; 3],
}

impl Grid {
    /// Cells of side ≥ 2 r_max + skin over the particles' bounding box, at most ~8
    /// per particle (a particle far away must not blow the grid up).
    fn new(x: &[DVec3], r_max: f64, skin: f64) -> Self {
        let (lo, hi) = x.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(l, h), p| (l.min(*p), h.max(*p)),
        );
        let extent = hi - lo;
        let mut cell = 2.0 * r_max + skin;
        let count = |c: f64| (extent / c).floor() + DVec3::ONE;
        let max_cells = (8 * x.len() + 1000) as f64;
        while count(cell).element_product() > max_cells {
            cell *= 1.5;
        }
        let d = count(cell);
        Self {
            lo,
            cell,
            dims: [d.x as usize, d.y as usize, d.z as usize],
        }
    }

    fn coord(&self, p: DVec3) -> [usize; 3] {
        let q = (p - self.lo) / self.cell;
        [
            (q.x as usize).min(self.dims[0] - 1),
            (q.y as usize).min(self.dims[1] - 1),
            (q.z as usize).min(self.dims[2] - 1),
        ]
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    fn len(&self) -> usize {
        self.dims.iter().product()
    }
}

/// The particles in cell order (a counting sort, ids ascending inside a cell), with
/// copies of their centres and radii in the same order so that the search reads
/// its candidates contiguously.
struct Binned {
    start: Vec<u32>,
    id: Vec<u32>,
    x: Vec<DVec3>,
    r: Vec<f64>,
}

impl Binned {
    fn new(grid: &Grid, x: &[DVec3], r: &[f64]) -> Self {
        let cells: Vec<usize> = x.iter().map(|p| grid.index(grid.coord(*p))).collect();
        let ncell = grid.len();
        let mut start = vec![0u32; ncell + 1];
        for &c in &cells {
            start[c + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let n = x.len();
        let (mut id, mut xs, mut rs) = (vec![0u32; n], vec![DVec3::ZERO; n], vec![0.0; n]);
        for (i, &c) in cells.iter().enumerate() {
            let k = fill[c] as usize;
            (id[k], xs[k], rs[k]) = (i as u32, x[i], r[i]);
            fill[c] += 1;
        }
        Self {
            start,
            id,
            x: xs,
            r: rs,
        }
    }
}

/// [`pairs`] into `out` (its old contents are dropped, its memory reused).
pub fn pairs_into(x: &[DVec3], r: &[f64], skin: f64, out: &mut Vec<(u32, u32)>) {
    out.clear();
    let n = x.len();
    if n < 2 {
        return;
    }
    let grid = Grid::new(x, r.iter().cloned().fold(0.0, f64::max), skin);
    let bins = Binned::new(&grid, x, r);
    // Chunks of consecutive i; concatenating the chunks in order keeps the list sorted
    // whatever the split.
    let ids: Vec<u32> = (0..n as u32).collect();
    let chunks: Vec<Vec<(u32, u32)>> = ids
        .par_chunks(512)
        .map(|chunk| {
            let mut found = Vec::with_capacity(chunk.len() * 8);
            for &i in chunk {
                partners(
                    &grid,
                    &bins,
                    i,
                    x[i as usize],
                    r[i as usize],
                    skin,
                    &mut found,
                );
            }
            found
        })
        .collect();
    for c in &chunks {
        out.extend_from_slice(c);
    }
}

/// Appends the pairs (i, j) of particle i (centre `xi`, radius `ri`) with j > i and
/// a surface gap below `skin` to `out`, ascending in j.
fn partners(
    grid: &Grid,
    bins: &Binned,
    i: u32,
    xi: DVec3,
    ri: f64,
    skin: f64,
    out: &mut Vec<(u32, u32)>,
) {
    let c = grid.coord(xi);
    let dims = grid.dims;
    let (z0, z1) = (c[2].saturating_sub(1), (c[2] + 1).min(dims[2] - 1));
    let (y0, y1) = (c[1].saturating_sub(1), (c[1] + 1).min(dims[1] - 1));
    let (x0, x1) = (c[0].saturating_sub(1), (c[0] + 1).min(dims[0] - 1));
    // Cells (x0..=x1, cy, cz) are contiguous in the cell index: up to nine runs.
    let mut runs = [(0usize, 0usize); 9];
    let mut candidates = 0;
    for (r, (cz, cy)) in (z0..=z1)
        .flat_map(|z| (y0..=y1).map(move |y| (z, y)))
        .enumerate()
    {
        let k0 = bins.start[grid.index([x0, cy, cz])] as usize;
        let k1 = bins.start[grid.index([x1, cy, cz]) + 1] as usize;
        runs[r] = (k0, k1);
        candidates += k1 - k0;
    }
    let first = out.len();
    out.resize(first + candidates, (i, 0));
    let mut len = first;
    // Branch-free: every candidate is written, the count advances on a hit.
    for &(k0, k1) in &runs {
        for k in k0..k1 {
            let cut = ri + bins.r[k] + skin;
            let hit = (bins.id[k] > i) & ((bins.x[k] - xi).length_squared() < cut * cut);
            out[len] = (i, bins.id[k]);
            len += usize::from(hit);
        }
    }
    out.truncate(len);
    out[first..].sort_unstable();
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
