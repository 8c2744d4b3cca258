//! The ordered stage list of one time step (read it like a YADE engine list):
//!
//! 1. `integrate::kick_drift_pack`: half kick with the previous forces, drift (and,
//!    in the same pass, the contact records and the largest displacements since the
//!    neighbour build and since the near-list refresh, `near`); then
//!    `clump::kick_drift` moves the rigid clumps and places their members;
//! 2. walls: move (prescribed velocity or force control);
//! 3. `neighbour`: rebuild the cell list if the skin is used up (histories carried);
//! 4. `forces::contact_forces`: every sphere–sphere contact (`pair_forces`) and,
//!    side by side in the same fork–join, every sphere–wall contact
//!    (`wall_forces`), each into its own slot;
//! 5. `forces::gather_kick`: ordered per-particle sums, gravity, wall totals, and
//!    the second half kick in the same pass; then `clump::kick` for the clumps;
//! 6. clock, and every [`QUARANTINE_EVERY`] steps the non-finite check.

use std::time::{Duration, Instant};

use super::Solver;
use super::clump;
use super::forces::{contact_forces, gather, gather_kick, pack, pair_forces, wall_forces};
use super::integrate::kick_drift_pack;
use super::neighbour::{needs_rebuild_after, rebuild};
use super::quarantine::{self, NonFinite};

/// Steps between two non-finite checks.
pub const QUARANTINE_EVERY: u64 = 100;

/// Wall-clock time per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StageTimers {
    /// Integration (both halves).
    pub integrate: Duration,
    /// Wall motion.
    pub walls: Duration,
    /// Neighbour rebuilds.
    pub neighbour: Duration,
    /// Pair and wall forces together (they run side by side).
    pub contact_forces: Duration,
    /// Pair forces (overlaps the wall forces in time).
    pub pair_forces: Duration,
    /// Wall forces (overlaps the pair forces in time).
    pub wall_forces: Duration,
    /// Gather.
    pub gather: Duration,
}

impl StageTimers {
    /// The stages in seconds: integrate, walls, neighbour, contact forces, pair
    /// forces, wall forces, gather (pair and wall forces overlap inside the
    /// contact forces).
    pub fn seconds(&self) -> [f64; 7] {
        [
            self.integrate,
            self.walls,
            self.neighbour,
            self.contact_forces,
            self.pair_forces,
            self.wall_forces,
            self.gather,
        ]
        .map(|d| d.as_secs_f64())
    }

    /// One line of [`Self::seconds`] for the bench printouts.
    pub fn line(st: &[f64; 7]) -> String {
        format!(
            "stages [s]: integrate {:.2}, walls {:.2}, neighbour {:.2}, contact forces {:.2} (pair {:.2} beside wall {:.2}), gather+kick {:.2}",
            st[0], st[1], st[2], st[3], st[4], st[5], st[6]
        )
    }
}

impl Solver {
    /// Forces of the current state (after particles or walls were added).
    pub(crate) fn prime(&mut self) {
        if self.interactions.stale(&self.system) {
            self.interactions = super::forces::Interactions::new(&self.system);
        }
        rebuild(&mut self.system, &mut self.adjacency);
        // A fresh system needs its initial forces (gravity, initial contacts) for the
        // first half kick; a restored or extended running state keeps the forces of
        // its last step (recomputing them with v(t) instead of v(t − Δt/2) would not
        // resume bit for bit). No contact history is advanced here.
        if self.system.step == 0 {
            let pair_contacts = self.system.pair_contacts.clone();
            let wall_contacts = self.system.wall_contacts.clone();
            self.forces_only();
            self.system.pair_contacts = pair_contacts;
            self.system.wall_contacts = wall_contacts;
            self.buffers.invalidate_touching();
        }
        self.primed = (self.system.particles.len(), self.system.walls.len());
    }

    fn forces_only(&mut self) {
        let (pl, wl) = (self.system.setup.particle_law, self.system.setup.wall_law);
        pack(&self.system, &mut self.buffers);
        pair_forces(&mut self.system, &self.interactions, &pl, &mut self.buffers);
        wall_forces(&mut self.system, &self.interactions, &wl, &mut self.buffers);
        gather(&mut self.system, &self.adjacency, &mut self.buffers);
    }

    /// Advances one time step through the stage list.
    pub fn step(&mut self) -> Result<(), NonFinite> {
        if self.primed != (self.system.particles.len(), self.system.walls.len())
            || self.system.positions_at_build.is_empty()
        {
            self.prime();
        }
        let dt = self.system.setup.time_step_s;
        let t0 = Instant::now();
        let buf = &mut self.buffers;
        let (mut max_displacement2, mut near2) = kick_drift_pack(
            &mut self.system.particles,
            (&self.system.positions_at_build, &buf.near.positions),
            &mut buf.packed,
            dt,
        );
        if !self.system.clumps.is_empty() {
            let (m2, n2) =
                clump::kick_drift(&mut self.system, &mut buf.packed, &buf.near.positions, dt);
            max_displacement2 = max_displacement2.max(m2);
            near2 = near2.max(n2);
        }
        buf.near.displacement2 = near2;
        let t1 = Instant::now();
        for w in &mut self.system.walls {
            w.advance(dt);
        }
        let t2 = Instant::now();
        if needs_rebuild_after(&self.system, max_displacement2) {
            rebuild(&mut self.system, &mut self.adjacency);
        }
        let t3 = Instant::now();
        let (pl, wl) = (self.system.setup.particle_law, self.system.setup.wall_law);
        let (t_pair, t_wall) = contact_forces(
            &mut self.system,
            &self.interactions,
            (&pl, &wl),
            &mut self.buffers,
        );
        let t5 = Instant::now();
        gather_kick(&mut self.system, &self.adjacency, &mut self.buffers, dt);
        if !self.system.clumps.is_empty() {
            clump::kick(&mut self.system, dt);
        }
        let t6 = Instant::now();
        let t7 = t6;
        self.system.step += 1;
        self.system.time_s += dt;
        let tm = &mut self.timers;
        tm.integrate += (t1 - t0) + (t7 - t6);
        tm.walls += t2 - t1;
        tm.neighbour += t3 - t2;
        tm.contact_forces += t5 - t3;
        tm.pair_forces += t_pair;
        tm.wall_forces += t_wall;
        tm.gather += t6 - t5;
        if self.system.step.is_multiple_of(QUARANTINE_EVERY) {
            quarantine::check(&self.system)?;
        }
        Ok(())
    }
}
