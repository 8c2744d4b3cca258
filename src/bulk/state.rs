//! Plain-data state of a bulk simulation: particle arrays (structure of arrays),
//! walls, contact lists with their histories. Everything here is serde data; the
//! solver's scratch buffers live elsewhere.

use glam::DVec3;
use serde::ser::SerializeStruct;
use serde::{Deserialize, Serialize, Serializer};

use super::wall::Wall;
use crate::contact::{CohesionHistory, ContactLaw, ContactState, Material, SavedContact};

/// One particle species: a sphere size of one material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Species {
    /// Radius [m].
    pub radius_m: f64,
    /// Material.
    pub material: Material,
}

impl Species {
    /// Mass ρ(4/3)πR³ [kg].
    pub fn mass_kg(&self) -> f64 {
        self.material.density_kg_m3 * self.volume_m3()
    }

    /// Volume (4/3)πR³ [m³].
    pub fn volume_m3(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.radius_m.powi(3)
    }
}

/// Particle arrays (SoA). Index = particle id; ids never change.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Centre positions [m].
    pub position: Vec<DVec3>,
    /// Velocities [m/s].
    pub velocity: Vec<DVec3>,
    /// Angular velocities [rad/s].
    pub angular_velocity: Vec<DVec3>,
    /// Total force of the last force evaluation [N] (gravity included).
    pub force: Vec<DVec3>,
    /// Total torque of the last force evaluation [N·m].
    pub torque: Vec<DVec3>,
    /// Radius [m].
    pub radius: Vec<f64>,
    /// Mass [kg].
    pub mass: Vec<f64>,
    /// Species index.
    pub species: Vec<u32>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a particle at rest.
    pub fn push(&mut self, species_index: u32, s: &Species, position: DVec3) {
        self.position.push(position);
        self.velocity.push(DVec3::ZERO);
        self.angular_velocity.push(DVec3::ZERO);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.radius.push(s.radius_m);
        self.mass.push(s.mass_kg());
        self.species.push(species_index);
    }

    /// Moment of inertia of a solid sphere, (2/5)mR² [kg·m²].
    pub fn inertia(&self, i: usize) -> f64 {
        0.4 * self.mass[i] * self.radius[i] * self.radius[i]
    }
}

/// Sphere–sphere contacts: the neighbour pairs (i < j, sorted) and one history each.
///
/// The contact history (`states`, 88 bytes a pair) is the hot record of the pair
/// loop; the cohesion add-ons keep theirs in a side table (`cohesion`), one entry
/// per pair while the particle law has an add-on, empty otherwise, so a run
/// without add-ons neither copies nor streams it. Saved as one record per pair
/// ([`SavedContact`]), the form written before the split.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(from = "SavedPairContacts")]
pub struct PairContacts {
    /// Pairs (i, j), i < j, sorted lexicographically.
    pub pairs: Vec<(u32, u32)>,
    /// Contact history of each pair (reset while apart).
    pub states: Vec<ContactState>,
    /// Add-on history of each pair (kept while apart): empty, or one per pair.
    pub cohesion: Vec<CohesionHistory>,
}

/// Key of a sphere–wall contact: particle, wall, primitive (triangle of a mesh, else 0).
pub type WallKey = (u32, u32, u32);

/// Sphere–wall contact candidates, sorted by key, with one history each (the add-on
/// history in a side table, as [`PairContacts`]).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(from = "SavedWallContacts")]
pub struct WallContacts {
    /// Keys, sorted.
    pub keys: Vec<WallKey>,
    /// Contact history of each candidate.
    pub states: Vec<ContactState>,
    /// Add-on history of each candidate: empty, or one per candidate.
    pub cohesion: Vec<CohesionHistory>,
}

/// Fits a side table to `n` contacts: one fresh entry each when it does not match
/// (an add-on just switched on, a state saved without add-on history).
pub(crate) fn fit_cohesion(cohesion: &mut Vec<CohesionHistory>, n: usize) {
    if cohesion.len() != n {
        cohesion.clear();
        cohesion.resize(n, CohesionHistory::default());
    }
}

/// True when `law` has a cohesion add-on; then `cohesion` is fitted to `n`
/// contacts ([`fit_cohesion`]), otherwise left untouched (the force stages).
pub(crate) fn add_on_table(
    law: &ContactLaw,
    cohesion: &mut Vec<CohesionHistory>,
    n: usize,
) -> bool {
    let on = law.is_cohesive();
    if on {
        fit_cohesion(cohesion, n);
    }
    on
}

/// Equal side tables, an empty one standing for `n` fresh entries.
fn same_cohesion(a: &[CohesionHistory], b: &[CohesionHistory], n: usize) -> bool {
    let at = |t: &[CohesionHistory], k: usize| t.get(k).copied().unwrap_or_default();
    (a.is_empty() || a.len() == n)
        && (b.is_empty() || b.len() == n)
        && (0..n).all(|k| at(a, k) == at(b, k))
}

impl PartialEq for PairContacts {
    fn eq(&self, o: &Self) -> bool {
        self.pairs == o.pairs
            && self.states == o.states
            && same_cohesion(&self.cohesion, &o.cohesion, self.states.len())
    }
}

impl PartialEq for WallContacts {
    fn eq(&self, o: &Self) -> bool {
        self.keys == o.keys
            && self.states == o.states
            && same_cohesion(&self.cohesion, &o.cohesion, self.states.len())
    }
}

/// The saved list of contact histories: one [`SavedContact`] per contact.
struct Joined<'a> {
    states: &'a [ContactState],
    cohesion: &'a [CohesionHistory],
}

impl Serialize for Joined<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(
            self.states.iter().enumerate().map(|(k, c)| {
                SavedContact::join(c, self.cohesion.get(k).copied().unwrap_or_default())
            }),
        )
    }
}

/// Splits saved histories; the side table is empty when every add-on is fresh.
fn split(saved: Vec<SavedContact>) -> (Vec<ContactState>, Vec<CohesionHistory>) {
    let states = saved.iter().map(SavedContact::contact).collect();
    let cohesion = if saved.iter().all(|s| s.cohesion.is_fresh()) {
        Vec::new()
    } else {
        saved.iter().map(|s| s.cohesion).collect()
    };
    (states, cohesion)
}

#[derive(Deserialize)]
struct SavedPairContacts {
    pairs: Vec<(u32, u32)>,
    states: Vec<SavedContact>,
}

impl From<SavedPairContacts> for PairContacts {
    fn from(s: SavedPairContacts) -> Self {
        let (states, cohesion) = split(s.states);
        Self {
            pairs: s.pairs,
            states,
            cohesion,
        }
    }
}

impl Serialize for PairContacts {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("PairContacts", 2)?;
        st.serialize_field("pairs", &self.pairs)?;
        let (states, cohesion) = (&self.states[..], &self.cohesion[..]);
        st.serialize_field("states", &Joined { states, cohesion })?;
        st.end()
    }
}

#[derive(Deserialize)]
struct SavedWallContacts {
    keys: Vec<WallKey>,
    states: Vec<SavedContact>,
}

impl From<SavedWallContacts> for WallContacts {
    fn from(s: SavedWallContacts) -> Self {
        let (states, cohesion) = split(s.states);
        Self {
            keys: s.keys,
            states,
            cohesion,
        }
    }
}

impl Serialize for WallContacts {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("WallContacts", 2)?;
        st.serialize_field("keys", &self.keys)?;
        let (states, cohesion) = (&self.states[..], &self.cohesion[..]);
        st.serialize_field("states", &Joined { states, cohesion })?;
        st.end()
    }
}

/// The physical set-up: species, laws, gravity, time step and skin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Setup {
    /// Species (index = `Particles::species`).
    pub species: Vec<Species>,
    /// Sphere–sphere law.
    pub particle_law: ContactLaw,
    /// Sphere–wall law.
    pub wall_law: ContactLaw,
    /// Gravity [m/s²].
    pub gravity: DVec3,
    /// Time step [s].
    pub time_step_s: f64,
    /// Verlet skin [m]: neighbour pairs are kept up to a surface gap of `skin_m`.
    pub skin_m: f64,
}

/// The whole simulation state (serde save/restore).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct System {
    /// Set-up.
    pub setup: Setup,
    /// Particles.
    pub particles: Particles,
    /// Walls.
    pub walls: Vec<Wall>,
    /// Sphere–sphere contacts.
    pub pair_contacts: PairContacts,
    /// Sphere–wall contacts.
    pub wall_contacts: WallContacts,
    /// Simulated time [s].
    pub time_s: f64,
    /// Steps taken.
    pub step: u64,
    /// Positions at the last neighbour build [m].
    pub positions_at_build: Vec<DVec3>,
    /// Wall offsets at the last neighbour build [m].
    pub wall_offsets_at_build: Vec<DVec3>,
    /// Number of neighbour builds so far.
    pub builds: u64,
    /// Parallel bonds formed so far (`Solver::form_bonds`); broken = formed − intact.
    #[serde(default)]
    pub bonds_formed: u64,
    /// Rigid clumps of member spheres ([`super::clump`]); empty for spheres only.
    #[serde(default)]
    pub clumps: super::clump::Clumps,
}

impl System {
    /// An empty system.
    pub fn new(setup: Setup) -> Self {
        Self {
            setup,
            particles: Particles::default(),
            walls: Vec::new(),
            pair_contacts: PairContacts::default(),
            wall_contacts: WallContacts::default(),
            time_s: 0.0,
            step: 0,
            positions_at_build: Vec::new(),
            wall_offsets_at_build: Vec::new(),
            builds: 0,
            bonds_formed: 0,
            clumps: Default::default(),
        }
    }

    /// Adds a particle of species `s` at `position`; returns its id.
    pub fn add_particle(&mut self, s: usize, position: DVec3) -> usize {
        let sp = self.setup.species[s];
        self.particles.push(s as u32, &sp, position);
        self.positions_at_build.clear(); // forces a rebuild
        self.particles.len() - 1
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, w: Wall) -> usize {
        self.walls.push(w);
        self.positions_at_build.clear();
        self.walls.len() - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A pair list as saved before the add-on history moved to a side table
    /// (`ContactState` with its `cohesion` field, left out while fresh).
    const OLD: &str = r#"{"pairs":[[0,1],[0,2]],"states":[
        {"normal":{"plastic_overlap":1e-6,"max_overlap":2e-6,"prev_overlap":1.5e-6,
         "k_adh":0.0,"evaluations":3},"shear_spring":[1e-3,0.0,0.0],"rolling_torque":[0.0,0.0,0.0]},
        {"normal":{"plastic_overlap":0.0,"max_overlap":0.0,"prev_overlap":0.0,"k_adh":0.0,
         "evaluations":0},"shear_spring":[0.0,0.0,0.0],"rolling_torque":[0.0,0.0,0.0],
         "cohesion":{"bridge":false,"bond":true,"bond_overlap0_m":-2e-6,"bond_shear_n":[0.0,5e-4,0.0]}}]}"#;

    #[test]
    fn old_pair_list_loads_into_the_side_table_and_saves_unchanged() {
        let pc: PairContacts = serde_json::from_str(OLD).unwrap();
        assert_eq!(pc.pairs, vec![(0, 1), (0, 2)]);
        assert_eq!(pc.states[0].normal.evaluations, 3);
        assert_eq!(pc.states[0].shear_spring, DVec3::new(1e-3, 0.0, 0.0));
        assert_eq!(pc.cohesion.len(), 2);
        assert!(pc.cohesion[0].is_fresh());
        assert!(pc.cohesion[1].bond && !pc.cohesion[1].bridge);
        assert_eq!(pc.cohesion[1].bond_overlap0_m, -2e-6);
        assert_eq!(pc.cohesion[1].bond_shear_n, DVec3::new(0.0, 5e-4, 0.0));
        // Written back in the old form, field for field.
        let back: serde_json::Value = serde_json::to_value(&pc).unwrap();
        let old: serde_json::Value = serde_json::from_str(OLD).unwrap();
        assert_eq!(back, old);
    }

    #[test]
    fn fresh_add_ons_leave_the_side_table_empty_and_compare_equal() {
        let mut pc: PairContacts = serde_json::from_str(OLD).unwrap();
        pc.cohesion[1] = CohesionHistory::default();
        let text = serde_json::to_string(&pc).unwrap();
        assert!(!text.contains("cohesion"), "{text}");
        let back: PairContacts = serde_json::from_str(&text).unwrap();
        assert!(back.cohesion.is_empty());
        // An empty table stands for fresh entries; a real bond does not compare equal.
        assert_eq!(back, pc);
        pc.cohesion[1].bond = true;
        assert_ne!(back, pc);
    }

    #[test]
    fn old_wall_list_with_a_bridge_loads() {
        let old = r#"{"keys":[[4,0,0]],"states":[{"normal":{"plastic_overlap":0.0,
            "max_overlap":0.0,"prev_overlap":0.0,"k_adh":0.0,"evaluations":0},
            "shear_force":[0.0,0.0,0.0],"rolling_torque":[0.0,0.0,0.0],
            "cohesion":{"bridge":true,"bond":false,"bond_overlap0_m":0.0,"bond_shear_n":[0.0,0.0,0.0]}}]}"#;
        let wc: WallContacts = serde_json::from_str(old).unwrap();
        assert_eq!(wc.keys, vec![(4, 0, 0)]);
        assert!(wc.cohesion[0].bridge);
        assert_eq!(wc.states[0], ContactState::default());
    }
}
