//! Forming the parallel bonds of a bonded soil structure at a stated time
//! (`contact::bond`; Potyondy & Cundall 2004). A protocol calls
//! [`Solver::form_bonds`] once, e.g. when the bed has settled and before the test
//! loads it: every particle pair whose surface gap is at most the law's
//! `formation_gap_m` (overlapping pairs included) gets an intact, stress-free bond.
//!
//! A bond lives in its pair's add-on history (the side table
//! `PairContacts::cohesion`), so it survives neighbour rebuilds while the pair
//! stays in the Verlet list (kept up to skin + reach, `ContactLaw::reach`);
//! a pair that leaves the list loses its history, and its bond counts as broken
//! ([`BondCounts::broken`] = formed − intact).

use super::Solver;
use super::neighbour::rebuild;
use super::state::{System, fit_cohesion};

/// Bond diagnostics of a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct BondCounts {
    /// Bonds formed so far.
    pub formed: u64,
    /// Bonds intact now.
    pub intact: u64,
    /// Broken (by stress, or by the pair leaving the neighbour list).
    pub broken: u64,
}

/// The bond counts of `sys`.
pub fn counts(sys: &System) -> BondCounts {
    let intact = sys.pair_contacts.cohesion.iter().filter(|h| h.bond).count() as u64;
    BondCounts {
        formed: sys.bonds_formed,
        intact,
        broken: sys.bonds_formed.saturating_sub(intact),
    }
}

impl Solver {
    /// Bonds every pair whose surface gap is ≤ the particle law's formation gap
    /// now (the bond is stress-free: δ₀ = the current overlap); returns the number
    /// formed. Pairs already bonded are left alone. Does nothing (0) when the law
    /// has no `bond` slot.
    pub fn form_bonds(&mut self) -> usize {
        let Some(b) = self.system.setup.particle_law.bond else {
            return 0;
        };
        if self.interactions.stale(&self.system) {
            self.interactions = super::forces::Interactions::new(&self.system);
        }
        rebuild(&mut self.system, &mut self.adjacency);
        let sys = &mut self.system;
        let (x, r) = (&sys.particles.position, &sys.particles.radius);
        let mut formed = 0;
        let pc = &mut sys.pair_contacts;
        fit_cohesion(&mut pc.cohesion, pc.pairs.len());
        for (&(i, j), h) in pc.pairs.iter().zip(pc.cohesion.iter_mut()) {
            let (i, j) = (i as usize, j as usize);
            let overlap = r[i] + r[j] - (x[j] - x[i]).length();
            if h.bond || -overlap > b.formation_gap_m {
                continue;
            }
            h.bond = true;
            h.bond_overlap0_m = overlap;
            h.bond_shear_n = glam::DVec3::ZERO;
            formed += 1;
        }
        sys.bonds_formed += formed as u64;
        self.buffers.invalidate_touching();
        formed
    }
}
