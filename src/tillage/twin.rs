//! The native twin of the LIGGGHTS tillage deck: the bed as LIGGGHTS's `read_data`
//! receives it (positions and velocities, no contact history) and the native law
//! with LIGGGHTS's tangential slot, so that a native pass differs from the deck only
//! in the engine. `edinburgh` takes the Mindlin no-slip stiffness k_t = 8G*√(R*δ)
//! for n ≠ 1 (no stiffness multiplier, docs/engines.md B5) and `tangential history`
//! stores the total shear displacement, F_t = −k_t s with the current k_t, capping
//! only the spring part (`tangential_model_history.h`; docs/engines.md B12). The
//! damping (`linear_k1`, the constant-k1 dashpot of `edinburgh`) and the EEPA normal
//! law are already LIGGGHTS's in the soil of `fixtures/bulk/`.

use super::run::Bed;
use crate::contact::tangential::{TangentialModel, TangentialSpring};

/// Which parts of the LIGGGHTS tangential slot the twin takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Twin {
    /// Mindlin k_t instead of the configuration's (linear K_tm) model.
    pub mindlin: bool,
    /// The total-displacement spring instead of the incremental one.
    pub total_displacement: bool,
    /// Forget every contact history, as `read_data` does.
    pub clear_history: bool,
}

impl Twin {
    /// The full LIGGGHTS twin: Mindlin, total displacement, no history.
    pub const LIGGGHTS: Twin = Twin {
        mindlin: true,
        total_displacement: true,
        clear_history: true,
    };
}

/// A copy of `bed` with the tangential slot of `twin` for particles and walls and,
/// when `time_step_s` is given, that step [s] instead of the native one.
pub fn twin_bed(bed: &Bed, twin: Twin, time_step_s: Option<f64>) -> Bed {
    let mut b = bed.clone();
    let setup = &mut b.system.setup;
    for law in [&mut setup.particle_law, &mut setup.wall_law] {
        if twin.mindlin {
            law.tangential.model = TangentialModel::Mindlin;
        }
        if twin.total_displacement {
            law.tangential.spring = TangentialSpring::TotalDisplacement;
        }
    }
    if let Some(dt) = time_step_s {
        setup.time_step_s = dt;
    }
    if twin.clear_history {
        let sys = &mut b.system;
        for s in sys
            .pair_contacts
            .states
            .iter_mut()
            .chain(sys.wall_contacts.states.iter_mut())
        {
            s.reset();
        }
        for h in sys
            .pair_contacts
            .cohesion
            .iter_mut()
            .chain(sys.wall_contacts.cohesion.iter_mut())
        {
            *h = Default::default();
        }
    }
    b
}
