//! Rigid walls: infinite planes, finite discs, finite surfaces of revolution
//! (cylinders and cones, contact on either side) and triangle meshes. Walls
//! translate (prescribed velocity, or force control: move until a target force).
//!
//! Each query is a pure closest-point function: the sphere centre against the wall
//! surface; the normal of the contact points from the sphere to the wall (i → j).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::contact::Material;

/// Which feature of a triangle holds the closest point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Feature {
    /// The open face (or any analytic surface).
    Face,
    /// An edge or a vertex (shared with neighbouring triangles).
    EdgeOrVertex,
}

/// Geometry of a wall in its own frame (before the wall's translation `offset`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// Infinite one-sided plane through `point`; `normal` (unit) points into the domain.
    Plane {
        /// A point of the plane [m].
        point: DVec3,
        /// Unit normal, towards the particles.
        normal: DVec3,
    },
    /// A flat disc of radius `radius` (two-sided).
    Disc {
        /// Centre [m].
        centre: DVec3,
        /// Unit normal.
        normal: DVec3,
        /// Radius [m].
        radius: f64,
    },
    /// Surface of revolution of the segment (s0, r0)–(s1, r1) in the meridian plane,
    /// s along `axis` from `base`: a cylinder for r0 = r1, a cone (frustum) otherwise.
    /// Two-sided, so particles inside and outside both touch it.
    Revolution {
        /// Point on the axis at s = 0 [m].
        base: DVec3,
        /// Unit axis.
        axis: DVec3,
        /// Axial start [m].
        s0: f64,
        /// Radius at s0 [m].
        r0: f64,
        /// Axial end [m] (> s0).
        s1: f64,
        /// Radius at s1 [m].
        r1: f64,
    },
    /// Triangles (vertices in m), two-sided.
    Mesh {
        /// Triangles.
        triangles: Vec<[DVec3; 3]>,
    },
}

/// How a wall moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Motion {
    /// At rest.
    Fixed,
    /// Constant prescribed velocity [m/s].
    Velocity(DVec3),
    /// Prescribed velocity until the force the particles exert on the wall, projected
    /// on −velocity (the resisting force), reaches `target_force_n`; then at rest.
    StopAtForce {
        /// Velocity [m/s].
        velocity: DVec3,
        /// Target resisting force [N].
        target_force_n: f64,
    },
}

/// A wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    /// Name (for outputs).
    pub name: String,
    /// Geometry in the wall frame.
    pub shape: Shape,
    /// Material (enters E*, G*).
    pub material: Material,
    /// Motion law.
    pub motion: Motion,
    /// Translation since creation [m].
    pub offset: DVec3,
    /// Current velocity [m/s].
    pub velocity: DVec3,
    /// Inactive walls exert no force (an opened outlet, a removed lid).
    pub active: bool,
    /// Force exerted by the particles on the wall in the last step [N].
    pub force: DVec3,
}

/// A contact of a sphere with a wall primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallHit {
    /// Overlap r − distance [m] (may be ≤ 0: a gap).
    pub overlap: f64,
    /// Unit normal from the sphere centre towards the wall.
    pub normal: DVec3,
    /// Closest point on the wall [m].
    pub point: DVec3,
    /// Feature of the closest point.
    pub feature: Feature,
}

impl Wall {
    fn new(name: &str, shape: Shape, material: Material) -> Self {
        Self {
            name: name.to_string(),
            shape,
            material,
            motion: Motion::Fixed,
            offset: DVec3::ZERO,
            velocity: DVec3::ZERO,
            active: true,
            force: DVec3::ZERO,
        }
    }

    /// Infinite plane through `point` with unit `normal` towards the particles.
    pub fn plane(name: &str, point: DVec3, normal: DVec3, material: Material) -> Self {
        Self::new(
            name,
            Shape::Plane {
                point,
                normal: normal.normalize(),
            },
            material,
        )
    }

    /// Disc of radius `radius`.
    pub fn disc(name: &str, centre: DVec3, normal: DVec3, radius: f64, material: Material) -> Self {
        Self::new(
            name,
            Shape::Disc {
                centre,
                normal: normal.normalize(),
                radius,
            },
            material,
        )
    }

    /// Finite cylinder of radius `radius` from `base` along `axis` for `height`.
    pub fn cylinder(
        name: &str,
        base: DVec3,
        axis: DVec3,
        radius: f64,
        height: f64,
        material: Material,
    ) -> Self {
        Self::new(
            name,
            Shape::Revolution {
                base,
                axis: axis.normalize(),
                s0: 0.0,
                r0: radius,
                s1: height,
                r1: radius,
            },
            material,
        )
    }

    /// Cone frustum: radius `r_base` at `base`, `r_top` at `base + height·axis`.
    pub fn cone(
        name: &str,
        base: DVec3,
        axis: DVec3,
        r_base: f64,
        r_top: f64,
        height: f64,
        material: Material,
    ) -> Self {
        Self::new(
            name,
            Shape::Revolution {
                base,
                axis: axis.normalize(),
                s0: 0.0,
                r0: r_base,
                s1: height,
                r1: r_top,
            },
            material,
        )
    }

    /// Triangle mesh.
    pub fn mesh(name: &str, triangles: Vec<[DVec3; 3]>, material: Material) -> Self {
        Self::new(name, Shape::Mesh { triangles }, material)
    }

    /// Sets the motion law (builder style).
    pub fn with_motion(mut self, motion: Motion) -> Self {
        self.set_motion(motion);
        self
    }

    /// Sets the motion law and the current velocity.
    pub fn set_motion(&mut self, motion: Motion) {
        self.motion = motion;
        self.velocity = match motion {
            Motion::Fixed => DVec3::ZERO,
            Motion::Velocity(v) | Motion::StopAtForce { velocity: v, .. } => v,
        };
    }

    /// Number of primitives (triangles of a mesh; 1 otherwise).
    pub fn primitives(&self) -> usize {
        match &self.shape {
            Shape::Mesh { triangles } => triangles.len(),
            _ => 1,
        }
    }

    /// Advances the wall by one step of `dt` [s] (called with the force of the
    /// previous step, so force control lags one step, as LIGGGHTS' servo does).
    pub fn advance(&mut self, dt: f64) {
        if let Motion::StopAtForce {
            velocity,
            target_force_n,
        } = self.motion
        {
            let dir = velocity.normalize_or_zero();
            if -self.force.dot(dir) >= target_force_n {
                self.motion = Motion::Fixed;
                self.velocity = DVec3::ZERO;
            }
        }
        self.offset += self.velocity * dt;
    }

    /// Cheap bound: true when a sphere at `c` of radius `r` may be within `margin`
    /// of primitive `prim`.
    pub fn near(&self, prim: usize, c: DVec3, r: f64, margin: f64) -> bool {
        if let Shape::Mesh { triangles } = &self.shape {
            let t = &triangles[prim];
            let p = c - self.offset;
            let lo = t[0].min(t[1]).min(t[2]) - DVec3::splat(r + margin);
            let hi = t[0].max(t[1]).max(t[2]) + DVec3::splat(r + margin);
            if p.cmplt(lo).any() || p.cmpgt(hi).any() {
                return false;
            }
        }
        self.hit(prim, c, r).overlap > -margin
    }

    /// Closest-point contact of a sphere (centre `c`, radius `r`) with primitive `prim`.
    pub fn hit(&self, prim: usize, c: DVec3, r: f64) -> WallHit {
        let p = c - self.offset;
        let (point, feature) = match &self.shape {
            Shape::Plane { point, normal } => {
                // One-sided: the overlap is measured along the normal even behind the plane.
                let d = (p - *point).dot(*normal);
                return WallHit {
                    overlap: r - d,
                    normal: -*normal,
                    point: c - *normal * d,
                    feature: Feature::Face,
                };
            }
            Shape::Disc {
                centre,
                normal,
                radius,
            } => {
                let v = p - *centre;
                let inplane = v - *normal * v.dot(*normal);
                let l = inplane.length();
                let q = if l > *radius {
                    *centre + inplane * (*radius / l)
                } else {
                    *centre + inplane
                };
                (q, Feature::Face)
            }
            Shape::Revolution {
                base,
                axis,
                s0,
                r0,
                s1,
                r1,
            } => (
                revolution_closest(p, *base, *axis, *s0, *r0, *s1, *r1),
                Feature::Face,
            ),
            Shape::Mesh { triangles } => {
                let t = &triangles[prim];
                closest_on_triangle(p, t[0], t[1], t[2])
            }
        };
        let v = point - p;
        let d = v.length();
        let normal = if d > 0.0 { v / d } else { DVec3::Z };
        WallHit {
            overlap: r - d,
            normal,
            point: point + self.offset,
            feature,
        }
    }
}

/// Closest point of the surface of revolution to `p`: the closest point of the
/// meridian segment in the (s, ρ) half-plane, lifted back to 3-D.
fn revolution_closest(
    p: DVec3,
    base: DVec3,
    axis: DVec3,
    s0: f64,
    r0: f64,
    s1: f64,
    r1: f64,
) -> DVec3 {
    let v = p - base;
    let s = v.dot(axis);
    let radial = v - axis * s;
    let rho = radial.length();
    let e_rho = if rho > 0.0 {
        radial / rho
    } else {
        axis.any_orthonormal_vector()
    };
    // Segment A = (s0, r0), B = (s1, r1); projection parameter t ∈ [0, 1].
    let (ds, dr) = (s1 - s0, r1 - r0);
    let t = (((s - s0) * ds + (rho - r0) * dr) / (ds * ds + dr * dr)).clamp(0.0, 1.0);
    let (sq, rq) = (s0 + t * ds, r0 + t * dr);
    base + axis * sq + e_rho * rq
}

/// Closest point on triangle abc to p (Ericson, *Real-Time Collision Detection*,
/// 2005, §5.1.5), with the feature that holds it.
pub fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::EdgeOrVertex);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::EdgeOrVertex);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3)), Feature::EdgeOrVertex);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::EdgeOrVertex);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6)), Feature::EdgeOrVertex);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return (
            b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))),
            Feature::EdgeOrVertex,
        );
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom), Feature::Face)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> Material {
        Material::from_shear_modulus(7e10, 0.3, 7850.0)
    }

    #[test]
    fn cylinder_is_touched_from_inside_and_outside() {
        let w = Wall::cylinder("c", DVec3::ZERO, DVec3::Z, 0.04, 0.2, steel());
        let h = w.hit(0, DVec3::new(0.039, 0.0, 0.1), 0.002);
        assert!((h.overlap - 0.001).abs() < 1e-15 && (h.normal - DVec3::X).length() < 1e-15);
        let h = w.hit(0, DVec3::new(0.0, -0.041, 0.1), 0.002);
        assert!((h.overlap - 0.001).abs() < 1e-15 && (h.normal - DVec3::Y).length() < 1e-15);
    }

    #[test]
    fn cone_distance_is_perpendicular_to_the_generator() {
        // 45° cone: r = s. A point on the axis at height s sees the wall at s/√2.
        let w = Wall::cone("k", DVec3::ZERO, DVec3::Z, 0.0, 0.1, 0.1, steel());
        let h = w.hit(0, DVec3::new(0.0, 0.0, 0.05), 0.05);
        assert!((h.overlap - (0.05 - 0.05 / 2f64.sqrt())).abs() < 1e-15);
    }

    #[test]
    fn triangle_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let (q, f) = closest_on_triangle(DVec3::new(0.2, 0.2, 1.0), a, b, c);
        assert!((q - DVec3::new(0.2, 0.2, 0.0)).length() < 1e-15 && f == Feature::Face);
        assert_eq!(
            closest_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c).0,
            a
        );
        assert_eq!(
            closest_on_triangle(DVec3::new(0.5, -1.0, 0.0), a, b, c).0,
            DVec3::new(0.5, 0.0, 0.0)
        );
    }
}
