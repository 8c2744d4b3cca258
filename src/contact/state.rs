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
/// Two histories are equal when their physical fields are (`k_adh_current` is a cache).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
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
    pub evaluations: u32,
    /// `k_adh` is the surface-energy value at the current δp and its contact radius,
    /// so the next evaluation reuses it while δp stays (the same value, without its
    /// roots; EEPA with surface energy only). Not saved: a loaded history
    /// recomputes k_adh once, to the same bits.
    #[serde(skip)]
    pub k_adh_current: bool,
}

impl PartialEq for NormalHistory {
    fn eq(&self, o: &Self) -> bool {
        // Destructured in full, so a new field has to be placed here or left out.
        let Self {
            plastic_overlap,
            max_overlap,
            prev_overlap,
            k_adh,
            evaluations,
            k_adh_current: _,
        } = *self;
        (plastic_overlap, max_overlap, prev_overlap, k_adh)
            == (o.plastic_overlap, o.max_overlap, o.prev_overlap, o.k_adh)
            && evaluations == o.evaluations
    }
}

/// History of the contact itself, one struct per slot: the hot per-pair record of
/// the bulk solver (88 bytes). The cohesion add-ons keep theirs apart
/// ([`CohesionHistory`], a side table in the bulk solver) because it outlives the
/// contact and is only needed when an add-on is on.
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

/// History of the cohesion add-ons: what a pair keeps while its surfaces are apart.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CohesionHistory {
    /// A liquid bridge holds the pair: set on contact, cleared at rupture
    /// (`capillary`; it does not re-form while apart).
    pub bridge: bool,
    /// An intact parallel bond holds the pair (`bond`; never re-formed once broken).
    pub bond: bool,
    /// Overlap δ₀ when the bond formed [m].
    pub bond_overlap0_m: f64,
    /// Bond shear force on body i [N].
    pub bond_shear_n: DVec3,
}

impl CohesionHistory {
    /// True when nothing holds the pair.
    pub fn is_fresh(&self) -> bool {
        *self == Self::default()
    }

    /// True when a liquid bridge or an intact bond holds the pair.
    #[inline]
    pub fn holds(&self) -> bool {
        self.bridge || self.bond
    }
}

impl ContactState {
    /// Forgets the contact history (normal, shear, rolling): called when the
    /// surfaces separate (LIGGGHTS `surfacesClose` resets the EEPA history; YADE
    /// erases the interaction). A bridge or a bond may still hold the pair: its
    /// [`CohesionHistory`] is kept apart and reset by the caller when it must go.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// True when the surfaces touched at the last evaluation (the history was
    /// evaluated since the contact formed).
    #[inline]
    pub fn is_touching(&self) -> bool {
        self.normal.evaluations != 0
    }
}

/// The whole history of a contact as it was saved before the split (one JSON
/// object per contact, `cohesion` left out while fresh): the on-disk form of the
/// bulk contact lists, read and written unchanged.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SavedContact {
    /// Normal slot.
    pub normal: NormalHistory,
    /// Tangential spring history.
    #[serde(alias = "shear_force")]
    pub shear_spring: DVec3,
    /// Rolling spring torque [N·m].
    pub rolling_torque: DVec3,
    /// Cohesion add-ons.
    #[serde(default, skip_serializing_if = "CohesionHistory::is_fresh")]
    pub cohesion: CohesionHistory,
}

impl SavedContact {
    /// Joins the two parts of a contact history.
    pub fn join(c: &ContactState, cohesion: CohesionHistory) -> Self {
        Self {
            normal: c.normal,
            shear_spring: c.shear_spring,
            rolling_torque: c.rolling_torque,
            cohesion,
        }
    }

    /// The contact part.
    pub fn contact(&self) -> ContactState {
        ContactState {
            normal: self.normal,
            shear_spring: self.shear_spring,
            rolling_torque: self.rolling_torque,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hot_record_is_88_bytes() {
        // NormalHistory 5 × 8 B + shear spring 24 B + rolling torque 24 B = 88 B
        // (128 B while the cohesion history was inside).
        assert_eq!(std::mem::size_of::<NormalHistory>(), 40);
        assert!(std::mem::size_of::<ContactState>() <= 88);
        assert_eq!(std::mem::size_of::<CohesionHistory>(), 40);
    }

    #[test]
    fn saved_contact_reads_the_old_record_with_and_without_cohesion() {
        let old = r#"{"normal":{"plastic_overlap":1e-6,"max_overlap":2e-6,"prev_overlap":1.5e-6,
            "k_adh":3.0,"evaluations":7},"shear_force":[1.0,2.0,3.0],"rolling_torque":[0.0,0.0,4.0],
            "cohesion":{"bridge":true,"bond":false,"bond_overlap0_m":0.0,"bond_shear_n":[0.0,0.0,0.0]}}"#;
        let s: SavedContact = serde_json::from_str(old).unwrap();
        assert_eq!(s.contact().normal.evaluations, 7);
        assert_eq!(s.contact().shear_spring, DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(s.contact().rolling_torque.z, 4.0);
        assert!(s.cohesion.bridge && !s.cohesion.bond);
        let back = serde_json::to_string(&SavedContact::join(&s.contact(), s.cohesion)).unwrap();
        assert_eq!(serde_json::from_str::<SavedContact>(&back).unwrap(), s);
        // Fresh cohesion is left out, as before the split.
        let fresh = SavedContact::join(&s.contact(), CohesionHistory::default());
        let text = serde_json::to_string(&fresh).unwrap();
        assert!(!text.contains("cohesion"), "{text}");
        let no_cohesion: SavedContact = serde_json::from_str(&text).unwrap();
        assert!(no_cohesion.cohesion.is_fresh());
    }
}
