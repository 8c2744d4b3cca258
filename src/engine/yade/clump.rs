//! YADE's own mass and inertia of a two-sphere clump: the engine check of the
//! native clump inertia (`bulk::clump`, the solid union with its lens once).
//! YADE 2023.02a `O.bodies.appendClumped(members, discretization=N)` integrates
//! the union's volume and second moments on a grid of N cells per smallest
//! radius (its `Clump::updateProperties`), so an overlapping pair is not two
//! full spheres there either. The script prints one JSON line; SI units.

use std::path::Path;

use serde::Deserialize;

use crate::engine::{Deck, EngineKind};
use crate::error::{Error, Result};

/// Grid cells per member radius: YADE's integration error falls as 1/N; at 160
/// the mass of an α = 1.5 dimer is within 1e-4 of the closed form (docs/bulk.md).
pub const DISCRETIZATION: u32 = 160;

/// What YADE reports of a clump.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct ClumpProperties {
    /// Mass [kg].
    pub mass_kg: f64,
    /// Principal moments about the centre of mass, ascending [kg·m²] (a dimer:
    /// the axial one, then the two transverse ones).
    pub principal_inertia_kg_m2: [f64; 3],
}

/// The script for two spheres of radius `r` whose centres are `d` apart along x,
/// of density `rho` [kg/m³].
pub fn dimer_deck(r: f64, d: f64, rho: f64) -> Deck {
    let script = format!(
        "# dem-xcheck: mass and inertia of a two-sphere clump (YADE appendClumped)\n\
         # Run: yade -n -j1 -x clump.py   (output: one JSON line in clump.out)\n\
         import json\n\
         m = O.materials.append(FrictMat(young=1e7, poisson=0.3, density={rho:e}, frictionAngle=0.5))\n\
         members = [sphere((-{h:e}, 0, 0), {r:e}, material=m), sphere(({h:e}, 0, 0), {r:e}, material=m)]\n\
         cid, ids = O.bodies.appendClumped(members, discretization={DISCRETIZATION})\n\
         s = O.bodies[cid].state\n\
         out = {{'mass_kg': s.mass, 'principal_inertia_kg_m2': sorted([s.inertia[0], s.inertia[1], s.inertia[2]])}}\n\
         open('clump.out', 'w').write(json.dumps(out) + '\\n')\n",
        h = 0.5 * d,
    );
    Deck {
        engine: EngineKind::Yade,
        case: "clump-dimer".into(),
        case_sha256: String::new(),
        files: vec![("clump.py".into(), script)],
        output: "clump.out".into(),
        args: vec!["-n".into(), "-j1".into(), "-x".into(), "clump.py".into()],
        expected_points: 1,
        timeout_s: 120,
    }
}

/// Parses the script's output line; a missing, malformed or non-finite value is
/// an error naming the deck's output.
pub fn parse(text: &str) -> Result<ClumpProperties> {
    let line = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let p: ClumpProperties = serde_json::from_str(line)
        .map_err(|e| Error::Engine(format!("yade clump.out: {e} in {line:?}")))?;
    let finite = p.mass_kg.is_finite() && p.principal_inertia_kg_m2.iter().all(|x| x.is_finite());
    if !finite || p.mass_kg <= 0.0 {
        return Err(Error::Engine(format!(
            "yade clump.out: non-finite or non-positive values in {line:?}"
        )));
    }
    Ok(p)
}

/// Writes and runs the dimer script with YADE `exe` in `dir`.
pub fn run_dimer(exe: &Path, r: f64, d: f64, rho: f64, dir: &Path) -> Result<ClumpProperties> {
    let deck = dimer_deck(r, d, rho);
    deck.write(dir)?;
    let text = crate::engine::process::run_to_text(exe, &deck, dir, &[])?;
    parse(&text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_line_is_read_and_bad_values_are_errors() {
        let p = parse(
            "{\"mass_kg\": 4189.25, \"principal_inertia_kg_m2\": [1256.28, 2179.95, 2179.95]}\n",
        )
        .unwrap();
        assert_eq!(p.mass_kg, 4189.25);
        assert_eq!(p.principal_inertia_kg_m2[1], 2179.95);
        assert!(parse("").is_err());
        assert!(parse("{\"mass_kg\": NaN, \"principal_inertia_kg_m2\": [1, 2, 2]}").is_err());
        assert!(parse("{\"mass_kg\": -1.0, \"principal_inertia_kg_m2\": [1, 2, 2]}").is_err());
    }

    #[test]
    fn script_places_the_members_and_names_its_output() {
        let d = dimer_deck(0.84, 0.84, 1000.0);
        let s = &d.files[0].1;
        assert!(s.contains("sphere((-4.2e-1, 0, 0), 8.4e-1"), "{s}");
        assert!(s.contains("discretization=160"));
        assert_eq!(d.output, "clump.out");
    }
}
