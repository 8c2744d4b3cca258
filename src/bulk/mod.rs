//! The native bulk DEM solver: spheres of any size distribution, gravity, rigid
//! walls (planes, discs, cylinders, cones, STL meshes) that translate under
//! prescribed velocity or force control, and the crate's only contact law
//! ([`crate::contact::evaluate`]) for every contact.
//!
//! * state: [`System`] (plain serde data: particle arrays, walls, contact lists with
//!   their histories); the [`Solver`] adds only scratch buffers and timers;
//! * time integration: velocity Verlet with rotation ([`integrate`]); rigid
//!   clumps of spheres ([`clump`]);
//! * the ordered stage list of one step: [`Solver::step`] ([`step`]);
//! * neighbour search: cell list with a Verlet skin ([`neighbour`]);
//! * parallel with rayon and bit-identical for any thread count ([`forces`]).

pub mod bonds;
pub mod cli;
pub mod clump;
pub mod diagnostics;
pub mod forces;
pub mod insert;
pub mod integrate;
mod near;
pub mod neighbour;
pub mod quarantine;
pub mod state;
pub mod step;
pub mod stl;
pub mod timestep;
pub mod vtk;
pub mod wall;

use std::time::Instant;

pub use diagnostics::Diagnostics;
pub use quarantine::NonFinite;
pub use state::{Particles, Setup, Species, System};
pub use step::StageTimers;
pub use wall::{Motion, Shape, Wall};

/// The solver: a [`System`] plus scratch (law tables, adjacency, load buffers).
#[derive(Debug, Clone)]
pub struct Solver {
    /// The state (public plain data).
    pub system: System,
    /// Per-stage wall-clock timers.
    pub timers: StageTimers,
    interactions: forces::Interactions,
    adjacency: neighbour::Adjacency,
    buffers: forces::ForceBuffers,
    primed: (usize, usize),
    /// Print a progress line (steps per second) to stderr this often [s of wall time].
    pub progress_every_s: Option<f64>,
}

impl Solver {
    /// A solver for `system`.
    pub fn new(system: System) -> Self {
        let interactions = forces::Interactions::new(&system);
        Self {
            system,
            timers: StageTimers::default(),
            interactions,
            adjacency: Default::default(),
            buffers: Default::default(),
            primed: (usize::MAX, usize::MAX),
            progress_every_s: None,
        }
    }

    /// Runs `steps` steps.
    pub fn run(&mut self, steps: u64) -> Result<(), NonFinite> {
        self.run_while(steps, |_| true).map(|_| ())
    }

    /// Runs up to `max_steps` steps while `keep_going(&System)` holds (checked after
    /// every step). Returns the number of steps taken. Prints progress when
    /// `progress_every_s` is set.
    ///
    /// The loop runs on a rayon worker (`rayon::scope`), so small systems, whose
    /// parallel loops are a single chunk, do not cross threads at every stage.
    pub fn run_while(
        &mut self,
        max_steps: u64,
        keep_going: impl FnMut(&System) -> bool + Send,
    ) -> Result<u64, NonFinite> {
        if rayon::current_thread_index().is_some() {
            self.run_loop(max_steps, keep_going)
        } else {
            rayon::scope(|_| self.run_loop(max_steps, keep_going))
        }
    }

    fn run_loop(
        &mut self,
        max_steps: u64,
        mut keep_going: impl FnMut(&System) -> bool,
    ) -> Result<u64, NonFinite> {
        let start = Instant::now();
        let mut last = start;
        let mut last_step = 0u64;
        for k in 0..max_steps {
            self.step()?;
            if let Some(every) = self.progress_every_s
                && k % 64 == 0
                && last.elapsed().as_secs_f64() >= every
            {
                let now = Instant::now();
                let rate = (k + 1 - last_step) as f64 / (now - last).as_secs_f64();
                let d = Diagnostics::of(&self.system);
                eprintln!(
                    "  step {:>9}  t = {:.4} s  KE = {:.3e} J  contacts = {}  {:.0} steps/s ({:.2e} particle-steps/s)",
                    self.system.step,
                    self.system.time_s,
                    d.kinetic_energy_j + d.rotational_energy_j,
                    d.pair_contacts,
                    rate,
                    rate * self.system.particles.len() as f64
                );
                last = now;
                last_step = k + 1;
            }
            if !keep_going(&self.system) {
                quarantine::check(&self.system)?;
                return Ok(k + 1);
            }
        }
        quarantine::check(&self.system)?;
        Ok(max_steps)
    }

    /// Sets the near gap of the batched pair stage as a fraction of the Verlet skin
    /// (default 0.1; see `near`). A speed knob only: the forces are the same bits
    /// for any fraction in (0, 1]; anything else is an error.
    pub fn set_near_gap_fraction(&mut self, fraction: f64) -> Result<(), crate::error::Error> {
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(crate::error::Error::Invalid(format!(
                "near gap fraction {fraction}: must be in (0, 1] of the skin"
            )));
        }
        self.buffers.near.fraction = Some(fraction);
        Ok(())
    }

    /// Refreshes of the near list so far (none for a law the pair stage does not
    /// batch; at least one per neighbour build otherwise).
    pub fn near_refreshes(&self) -> u64 {
        self.buffers.near.refreshes
    }

    /// Number of sphere–sphere contacts currently touching.
    pub fn touching_pairs(&self) -> usize {
        self.system
            .pair_contacts
            .states
            .iter()
            .filter(|s| s.normal.evaluations > 0)
            .count()
    }
}
