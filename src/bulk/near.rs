//! The near list: the second level of a two-level Verlet list. The neighbour list
//! keeps every pair within the skin (a surface gap below `skin_m`) and is rebuilt
//! from the cell list when a particle has moved by half the skin. The near list
//! keeps, of those, the pairs whose gap was below a fraction of the skin
//! ([`NEAR_FRACTION`]) when it was last refreshed, and is refreshed from the
//! neighbour list (no cell list) when a particle has moved by half *that* gap. A
//! pair left out cannot touch before then, so the pair stage reads only the near
//! pairs: in a settled bed most of them touch, while about half of the skin pairs
//! do not (settle case: 56 % of 32 900). The forces are those of the full list,
//! bit for bit: a pair left out is apart, with a fresh history and no load.

use glam::DVec3;

use super::forces::Packed;

/// Near gap as a fraction of the Verlet skin, by default. In the settle bench
/// (skin 1 mm, 5 mm spheres) 0.1 keeps 27 300 of the 32 900 skin pairs, of which
/// 18 300 touch, and runs the one-thread pair stage in 6.8 s against 7.0 s at 0.25
/// and 7.8 s without the list (docs/bulk.md, "A near list").
pub(crate) const NEAR_FRACTION: f64 = 0.1;

/// Squared centre distance below which a pair of radii sum `sum` [m] is near: the
/// surface gap is below `gap_m` [m].
#[inline(always)]
pub(crate) fn reach2(sum: f64, gap_m: f64) -> f64 {
    let reach = sum + gap_m;
    reach * reach
}

/// Pairs of the neighbour list that can touch before the next refresh.
#[derive(Debug, Clone, Default)]
pub(crate) struct NearList {
    /// Indices into the pair list of the pairs with a surface gap below `gap_m` at
    /// the refresh, increasing.
    pub(crate) contacts: Vec<u32>,
    /// Particle positions at the refresh [m].
    pub(crate) positions: Vec<DVec3>,
    /// Near gap of the refresh [m].
    gap_m: f64,
    /// Neighbour build the list was taken from.
    build: Option<u64>,
    /// Largest squared displacement of a particle since the refresh [m²] (set by
    /// the step; ∞ when unknown).
    pub(crate) displacement2: f64,
    /// Near gap as a fraction of the skin (`None`: [`NEAR_FRACTION`]).
    pub(crate) fraction: Option<f64>,
    /// Refreshes so far.
    pub(crate) refreshes: u64,
    /// Near pairs found by each part of the pair stage in a refresh (reused buffers).
    pub(crate) pieces: Vec<Vec<u32>>,
}

impl NearList {
    /// The near gap for a Verlet skin of `skin_m` [m].
    pub(crate) fn gap_m(&self, skin_m: f64) -> f64 {
        skin_m * self.fraction.unwrap_or(NEAR_FRACTION)
    }

    /// True when a pair left out may touch by now: the neighbour list was rebuilt,
    /// the gap changed, or two particles may have closed the near gap
    /// (2 × the largest displacement ≥ gap, the criterion of the neighbour list).
    pub(crate) fn stale(&self, build: u64, gap_m: f64, particles: usize) -> bool {
        self.build != Some(build)
            || self.gap_m != gap_m
            || self.positions.len() != particles
            // A margin far above round-off of the squared distances.
            || 2.0 * self.displacement2.sqrt() >= (1.0 - 1e-6) * gap_m
            || self.displacement2.is_nan()
    }

    /// Starts a refresh from the current records `packed`: the list is emptied for
    /// the pair stage to fill in the same pass as the forces,
    /// and displacements are measured from here.
    pub(crate) fn restart(&mut self, packed: &[Packed], build: u64, gap_m: f64) {
        self.contacts.clear();
        self.positions.clear();
        self.positions.extend(packed.iter().map(|p| p.x));
        (self.gap_m, self.build, self.displacement2) = (gap_m, Some(build), 0.0);
        self.refreshes += 1;
    }

    /// Joins the parts' near pairs ([`NearList::pieces`]), in part order, after
    /// [`NearList::restart`].
    pub(crate) fn join_pieces(&mut self) {
        self.contacts.clear();
        for p in &self.pieces {
            self.contacts.extend_from_slice(p);
        }
    }

    /// The reference refresh: a pass of its own over `pairs` (tests compare the
    /// fused pass of the pair stage with it).
    #[cfg(test)]
    pub(crate) fn refresh(
        &mut self,
        pairs: &[(u32, u32)],
        packed: &[Packed],
        build: u64,
        gap_m: f64,
    ) {
        self.restart(packed, build, gap_m);
        self.contacts.extend(
            pairs
                .iter()
                .enumerate()
                .filter(|&(_, &(i, j))| {
                    let (a, b) = (&packed[i as usize], &packed[j as usize]);
                    (b.x - a.x).length_squared() < reach2(a.r + b.r, gap_m)
                })
                .map(|(k, _)| k as u32),
        );
    }

    /// Forgets the list (the next pair stage refreshes it).
    pub(crate) fn invalidate(&mut self) {
        self.build = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64) -> Packed {
        Packed {
            x: DVec3::new(x, 0.0, 0.0),
            r: 1e-3,
            ..Packed::default()
        }
    }

    #[test]
    fn keeps_the_pairs_within_the_near_gap_and_goes_stale_at_half_of_it() {
        // Gaps: 0–1 overlap 0.5 mm, 1–2 gap 0.2 mm, 2–3 gap 0.3 mm; near gap 0.25 mm.
        let packed = [at(0.0), at(1.5e-3), at(3.7e-3), at(6.0e-3)];
        let pairs = [(0, 1), (1, 2), (2, 3)];
        let mut near = NearList::default();
        assert!(near.stale(4, 2.5e-4, 4));
        near.refresh(&pairs, &packed, 4, 2.5e-4);
        assert_eq!(near.contacts, [0, 1]);
        assert!(!near.stale(4, 2.5e-4, 4));
        // Two particles moving 0.124 mm each cannot close the 0.25 mm gap; 0.125 mm can.
        near.displacement2 = 1.24e-4f64.powi(2);
        assert!(!near.stale(4, 2.5e-4, 4));
        near.displacement2 = 1.25e-4f64.powi(2) * (1.0 - 1e-12);
        assert!(near.stale(4, 2.5e-4, 4));
        near.displacement2 = 0.0;
        assert!(near.stale(5, 2.5e-4, 4), "a rebuild");
        assert!(near.stale(4, 2.0e-4, 4), "another gap");
        assert!(near.stale(4, 2.5e-4, 5), "another particle count");
        near.displacement2 = f64::INFINITY;
        assert!(near.stale(4, 2.5e-4, 4), "unknown displacement");
        near.displacement2 = 0.0;
        near.invalidate();
        assert!(near.stale(4, 2.5e-4, 4));
    }
}
