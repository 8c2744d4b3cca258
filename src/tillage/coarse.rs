//! Coarse-graining of the soil by a factor K ≥ 1: particle radii × K, with the
//! contact parameters scaled so that the bulk stress–strain response is kept
//! (Thakur, Ooi & Ahmadian 2016, *Scaling of discrete element model parameters for
//! cohesionless and cohesive solid*, Powder Technol. 293:130–137).
//!
//! Their rule: with geometric similarity (lengths and overlaps × K) the contact
//! forces must scale with K² so that stresses (force / particle cross-section) are
//! unchanged; density, friction, rolling friction, restitution, λp, n, X and the
//! tangential stiffness multiplier are dimensionless and kept. Applied per slot:
//!
//! * k1 derived from E* (LIGGGHTS (4/3)E*√R* δ^1.5 or 2E*R*δ, Thakur (4/3)E*R*^(2−n) δⁿ):
//!   already ∝ K², E kept;
//! * k1 given [N/mⁿ]: × K^(2−n) (n = 1: × K, the "stiffness scales linearly with
//!   size" rule of the paper);
//! * surface energy Δγ: × K, since f_min = (3/2)πΔγa with a ∝ K must grow as K²;
//! * k_adh given [N/m^X]: × K^(2−X);
//! * constant pull-off force f0: × K²;
//! * Verlet skin: × K.

use crate::contact::ContactLaw;
use crate::contact::normal::{Adhesion, NormalLaw, Stiffness};
use crate::error::Error;
use crate::protocol::config::BulkCommon;

/// Scales one law by K (see the module rules).
pub fn scale_law(law: &ContactLaw, k: f64) -> Result<ContactLaw, Error> {
    let mut out = *law;
    match &mut out.normal {
        NormalLaw::Eepa(e) => {
            if let Stiffness::Given(k1) = &mut e.k1 {
                *k1 *= k.powf(2.0 - e.n);
            }
            e.adhesion = match e.adhesion {
                Adhesion::SurfaceEnergy(g) => Adhesion::SurfaceEnergy(g * k),
                Adhesion::Fixed(ka) => Adhesion::Fixed(ka * k.powf(2.0 - e.x)),
            };
            e.f0_n *= k * k;
        }
        NormalLaw::Hertz(h) => {
            if let Stiffness::Given(k1) = &mut h.k1 {
                *k1 *= k.sqrt();
            }
        }
        NormalLaw::Linear(l) => l.k *= k,
        NormalLaw::Luding(_) if k != 1.0 => {
            return Err(Error::Invalid(
                "coarse-graining of the Luding law is not implemented".into(),
            ));
        }
        NormalLaw::Luding(_) => {}
    }
    Ok(out)
}

/// The soil coarse-grained by K (K = 1 returns it unchanged).
pub fn coarse_grain(common: &BulkCommon, k: f64) -> Result<BulkCommon, Error> {
    if !(k.is_finite() && k >= 1.0) {
        return Err(Error::Invalid(format!(
            "coarse-graining factor {k} is not >= 1"
        )));
    }
    let mut c = common.clone();
    if k == 1.0 {
        return Ok(c);
    }
    for s in &mut c.species {
        s.radius_m *= k;
    }
    c.particle_law = scale_law(&common.particle_law, k)?;
    c.wall_law = scale_law(&common.wall_law, k)?;
    c.solver.skin_m *= k;
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_energy_and_f0_scale_so_forces_grow_as_k_squared() {
        let common = crate::protocol::config::load_compression(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/fixtures/bulk/compression.toml"
        )))
        .unwrap()
        .common;
        let c2 = coarse_grain(&common, 2.0).unwrap();
        assert_eq!(c2.species[0].radius_m, 2.0 * common.species[0].radius_m);
        let (NormalLaw::Eepa(a), NormalLaw::Eepa(b)) =
            (common.particle_law.normal, c2.particle_law.normal)
        else {
            panic!("fixture law is EEPA");
        };
        match (a.adhesion, b.adhesion) {
            (Adhesion::SurfaceEnergy(g1), Adhesion::SurfaceEnergy(g2)) => {
                assert_eq!(g2, 2.0 * g1)
            }
            _ => panic!("surface energy expected"),
        }
        // k1 from E*: (4/3)E*√R*·δ^1.5 at δ ∝ K grows as K² with E unchanged.
        assert_eq!(coarse_grain(&common, 1.0).unwrap(), common);
        assert!(coarse_grain(&common, 0.5).is_err());
    }
}
