//! Per-contact history: plain data, one typed struct per slot.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Which branch of the normal law produced the force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// Virgin loading, f = f0 + k1 δⁿ.
    Loading,
    /// Unloading along k2, f = f0 + k2(δⁿ − δpⁿ), overlap decreasing.
    Unloading,
    /// Reloading along k2, overlap increasing (or stationary).
    Reloading,
    /// Adhesive branch, f = f0 − k_adh δ^X.
    Adhesive,
    /// No geometric overlap: no force, history reset.
    Separated,
}

impl Branch {
    /// Lower-case name used in CSV files.
    pub fn as_str(&self) -> &'static str {
        match self {
            Branch::Loading => "loading",
            Branch::Unloading => "unloading",
            Branch::Reloading => "reloading",
            Branch::Adhesive => "adhesive",
            Branch::Separated => "separated",
        }
    }

    /// Parses the CSV name.
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "loading" => Branch::Loading,
            "unloading" => Branch::Unloading,
            "reloading" => Branch::Reloading,
            "adhesive" => Branch::Adhesive,
            "separated" => Branch::Separated,
            _ => return None,
        })
    }

    /// The k2 branch, split by the direction of motion.
    pub fn k2_branch(overlap: f64, prev_overlap: f64) -> Self {
        if overlap < prev_overlap {
            Branch::Unloading
        } else {
            Branch::Reloading
        }
    }
}

/// History of the normal slot (EEPA, Luding, and the direction used by elastic laws).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct NormalHistory {
    /// Plastic overlap δp [m] (the zero-force overlap of the current k2 line).
    pub plastic_overlap: f64,
    /// Maximum overlap δmax [m] of the current loading history.
    pub max_overlap: f64,
    /// Overlap at the previous evaluation [m].
    pub prev_overlap: f64,
    /// Adhesive stiffness k_adh of the last evaluation [N/m^X].
    pub k_adh: f64,
    /// Number of evaluations since the contact was created.
    pub evaluations: u64,
}

/// History of the whole contact: one struct per slot.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactState {
    /// Normal slot.
    pub normal: NormalHistory,
    /// Tangential spring history, kept in the tangent plane: its force [N] for an
    /// incremental spring, its displacement [m] for a total-displacement one.
    #[serde(alias = "shear_force")]
    pub shear_spring: DVec3,
    /// Rolling spring torque [N·m] (EPSD2 only).
    pub rolling_torque: DVec3,
}

impl ContactState {
    /// Forgets everything: called when the surfaces separate (LIGGGHTS
    /// `surfacesClose` resets the EEPA history; YADE erases the interaction).
    pub fn reset(&mut self) {
        *self = Self::default();
    }
}
