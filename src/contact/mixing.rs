//! Pair mixing rules: the only place where two bodies become one contact.
//!
//! A wall is a body with infinite radius and infinite mass; its material still
//! enters E* and G*. Formulas follow Hertz–Mindlin theory as used by LIGGGHTS
//! (`global_properties.cpp`, `createYeff`/`createGeff`) and YADE
//! (`Ip2_FrictMat_FrictMat_MindlinPhys`).

use serde::{Deserialize, Serialize};

/// Elastic and inertial properties of one material (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Young's modulus E [Pa].
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio ν [-].
    pub poisson_ratio: f64,
    /// Density ρ [kg/m³].
    pub density_kg_m3: f64,
}

impl Material {
    /// Material from shear modulus G and ν, with E = 2G(1 + ν).
    pub fn from_shear_modulus(g_pa: f64, poisson_ratio: f64, density_kg_m3: f64) -> Self {
        Self {
            youngs_modulus_pa: 2.0 * g_pa * (1.0 + poisson_ratio),
            poisson_ratio,
            density_kg_m3,
        }
    }

    /// Shear modulus G = E / (2(1 + ν)) [Pa].
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// One side of a contact: a sphere or a wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Body {
    /// A sphere of radius `radius_m` [m].
    Sphere {
        /// Radius [m].
        radius_m: f64,
        /// Material.
        material: Material,
    },
    /// A rigid wall: infinite radius and mass.
    Wall {
        /// Material.
        material: Material,
    },
}

impl Body {
    /// The body's material.
    pub fn material(&self) -> &Material {
        match self {
            Body::Sphere { material, .. } | Body::Wall { material } => material,
        }
    }

    /// Radius [m], `None` for a wall.
    pub fn radius_m(&self) -> Option<f64> {
        match self {
            Body::Sphere { radius_m, .. } => Some(*radius_m),
            Body::Wall { .. } => None,
        }
    }

    /// Mass [kg] of a sphere, ρ·(4/3)πR³; `None` (infinite) for a wall.
    pub fn mass_kg(&self) -> Option<f64> {
        self.radius_m()
            .map(|r| self.material().density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
    }
}

/// Constants of one contact pair, computed once when the contact is created
/// (the role of YADE's Ip2 functors).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairParams {
    /// Effective Young's modulus E* = 1/[(1−νi²)/Ei + (1−νj²)/Ej] [Pa].
    pub e_star: f64,
    /// Effective shear modulus G* = 1/[(2−νi)/Gi + (2−νj)/Gj] [Pa].
    pub g_star: f64,
    /// Effective radius R* = RiRj/(Ri+Rj), or Ri against a wall [m].
    pub r_star: f64,
    /// Effective mass m* = mimj/(mi+mj), or mi against a wall [kg].
    pub m_star: f64,
    /// Radius of body i [m].
    pub radius_i: f64,
    /// Radius of body j [m]; `None` for a wall.
    pub radius_j: Option<f64>,
}

/// Harmonic combination x* = ab/(a+b) with an infinite second value giving `a`.
fn series(a: f64, b: Option<f64>) -> f64 {
    match b {
        Some(b) => a * b / (a + b),
        None => a,
    }
}

impl PairParams {
    /// Mixes two bodies. Body `i` must be a sphere; `j` may be a sphere or a wall.
    pub fn mix(i: &Body, j: &Body) -> Self {
        let (mi, mj) = (i.material(), j.material());
        let e_star = 1.0
            / ((1.0 - mi.poisson_ratio.powi(2)) / mi.youngs_modulus_pa
                + (1.0 - mj.poisson_ratio.powi(2)) / mj.youngs_modulus_pa);
        let g_star = 1.0
            / ((2.0 - mi.poisson_ratio) / mi.shear_modulus_pa()
                + (2.0 - mj.poisson_ratio) / mj.shear_modulus_pa());
        let radius_i = i.radius_m().expect("body i of a contact is a sphere");
        let radius_j = j.radius_m();
        let mass_i = i.mass_kg().expect("body i of a contact is a sphere");
        Self {
            e_star,
            g_star,
            r_star: series(radius_i, radius_j),
            m_star: series(mass_i, j.mass_kg()),
            radius_i,
            radius_j,
        }
    }

    /// True when body j is a wall.
    pub fn is_wall(&self) -> bool {
        self.radius_j.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn glass() -> Material {
        Material {
            youngs_modulus_pa: 4.8e10,
            poisson_ratio: 0.2,
            density_kg_m3: 2800.0,
        }
    }

    #[test]
    fn equal_spheres_halve_radius_mass_and_modulus() {
        let b = Body::Sphere {
            radius_m: 0.01,
            material: glass(),
        };
        let p = PairParams::mix(&b, &b);
        assert_relative_eq!(p.r_star, 0.005);
        assert_relative_eq!(
            p.e_star,
            4.8e10 / (2.0 * (1.0 - 0.04)),
            max_relative = 1e-15
        );
        let m = 2800.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-6;
        assert_relative_eq!(p.m_star, m / 2.0, max_relative = 1e-15);
        // G = E/(2(1+ν)) = 2e10; G* = G/(2(2−ν)) for identical bodies.
        assert_relative_eq!(p.g_star, 2.0e10 / (2.0 * 1.8), max_relative = 1e-15);
    }

    #[test]
    fn wall_is_infinite_radius_and_mass() {
        let s = Body::Sphere {
            radius_m: 0.1,
            material: glass(),
        };
        let w = Body::Wall { material: glass() };
        let p = PairParams::mix(&s, &w);
        assert!(p.is_wall());
        assert_eq!(p.r_star, 0.1);
        assert_relative_eq!(p.m_star, s.mass_kg().unwrap());
    }

    #[test]
    fn shear_modulus_round_trip() {
        let m = Material::from_shear_modulus(1.3e6, 0.38, 1251.0);
        assert_relative_eq!(m.youngs_modulus_pa, 3.588e6, max_relative = 1e-15);
        assert_relative_eq!(m.shear_modulus_pa(), 1.3e6, max_relative = 1e-15);
    }
}
