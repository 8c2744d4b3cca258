//! Parametric tillage tools as triangle meshes (SI units; X = travel direction,
//! Y = across the bin, Z = up; the tool tip at the origin, at working depth).
//!
//! The paper does not publish its tool; the default narrow tine (40 mm wide,
//! 16 mm thick, 20° rake from the vertical, i.e. leaning forwards at the tip) is an
//! assumption documented in `docs/tillage.md`.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A triangle, counter-clockwise seen from outside.
pub type Triangle = [DVec3; 3];

/// Tool geometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Tool {
    /// A flat narrow tine: a plate of `width_m` × `thickness_m` and `height_m`,
    /// inclined by `rake_deg` from the vertical (tip leading).
    Tine {
        /// Width across the travel direction [m].
        width_m: f64,
        /// Plate thickness along the travel direction [m].
        thickness_m: f64,
        /// Length of the plate from the tip upwards [m].
        height_m: f64,
        /// Rake angle from the vertical [deg]; > 0 puts the tip ahead of the top.
        rake_deg: f64,
    },
    /// A sweep: two wings in a V seen from above (apex leading) on a tine shank.
    Sweep {
        /// Overall wing span [m].
        span_m: f64,
        /// Wing sweep angle from the travel direction [deg].
        sweep_deg: f64,
        /// Wing and shank thickness [m].
        thickness_m: f64,
        /// Shank width [m].
        shank_width_m: f64,
        /// Shank height [m].
        height_m: f64,
    },
}

impl Default for Tool {
    fn default() -> Self {
        Tool::Tine {
            width_m: 0.04,
            thickness_m: 0.016,
            height_m: 0.2,
            rake_deg: 20.0,
        }
    }
}

/// Closed box mesh from its 8 corners (`c[0..4]` bottom, `c[4..8]` top, both
/// counter-clockwise seen from above): 12 triangles with outward normals.
fn hexahedron(c: [DVec3; 8]) -> Vec<Triangle> {
    let quads = [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    quads
        .iter()
        .flat_map(|q| [[c[q[0]], c[q[1]], c[q[2]]], [c[q[0]], c[q[2]], c[q[3]]]])
        .collect()
}

/// A plate centred on y = 0 between heights 0 and `h` (measured along its axis),
/// `t` thick in x and `w` wide in y, leaning by `rake` (rad) about the Y axis.
fn plate(w: f64, t: f64, h: f64, rake: f64, offset: DVec3) -> Vec<Triangle> {
    let up = DVec3::new(-rake.sin(), 0.0, rake.cos());
    let fwd = DVec3::new(rake.cos(), 0.0, rake.sin());
    let side = DVec3::Y;
    let corner = |a: f64, b: f64, c: f64| offset + fwd * (a * t) + side * (b * w) + up * (c * h);
    hexahedron([
        corner(0.5, -0.5, 0.0),
        corner(0.5, 0.5, 0.0),
        corner(-0.5, 0.5, 0.0),
        corner(-0.5, -0.5, 0.0),
        corner(0.5, -0.5, 1.0),
        corner(0.5, 0.5, 1.0),
        corner(-0.5, 0.5, 1.0),
        corner(-0.5, -0.5, 1.0),
    ])
}

impl Tool {
    /// Triangles of the tool with its tip at the origin.
    pub fn triangles(&self) -> Vec<Triangle> {
        match *self {
            Tool::Tine {
                width_m,
                thickness_m,
                height_m,
                rake_deg,
            } => plate(
                width_m,
                thickness_m,
                height_m,
                rake_deg.to_radians(),
                DVec3::ZERO,
            ),
            Tool::Sweep {
                span_m,
                sweep_deg,
                thickness_m,
                shank_width_m,
                height_m,
            } => {
                let mut t = plate(shank_width_m, thickness_m, height_m, 0.0, DVec3::ZERO);
                let a = sweep_deg.to_radians();
                let len = 0.5 * span_m / a.sin();
                for s in [-1.0, 1.0] {
                    // A wing: a thin flat box from the apex backwards at ±sweep.
                    let dir = DVec3::new(-a.cos(), s * a.sin(), 0.0);
                    let n = DVec3::new(s * a.sin(), a.cos(), 0.0) * (0.5 * thickness_m);
                    let up = DVec3::Z * thickness_m;
                    let (p0, p1) = (DVec3::ZERO, dir * len);
                    t.extend(hexahedron([
                        p0 - n,
                        p1 - n,
                        p1 + n,
                        p0 + n,
                        p0 - n + up,
                        p1 - n + up,
                        p1 + n + up,
                        p0 + n + up,
                    ]));
                }
                t
            }
        }
    }

    /// Frontal width of the tool [m] (across the travel direction).
    pub fn width_m(&self) -> f64 {
        match *self {
            Tool::Tine { width_m, .. } => width_m,
            Tool::Sweep { span_m, .. } => span_m,
        }
    }
}

/// ASCII STL text of a mesh (coordinates in metres).
pub fn to_stl(name: &str, tris: &[Triangle]) -> String {
    let mut s = format!("solid {name}\n");
    for t in tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        s.push_str(&format!(
            "  facet normal {:e} {:e} {:e}\n    outer loop\n",
            n.x, n.y, n.z
        ));
        for v in t {
            s.push_str(&format!("      vertex {:e} {:e} {:e}\n", v.x, v.y, v.z));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str(&format!("endsolid {name}\n"));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Volume of a closed mesh by the divergence theorem, Σ v0·(v1 × v2)/6.
    fn volume(t: &[Triangle]) -> f64 {
        t.iter().map(|t| t[0].dot(t[1].cross(t[2])) / 6.0).sum()
    }

    #[test]
    fn tine_is_a_closed_outward_plate_of_the_right_volume() {
        let tool = Tool::default();
        let t = tool.triangles();
        assert_eq!(t.len(), 12);
        // w·t·h whatever the rake (a sheared box keeps its volume).
        assert!(
            (volume(&t) - 0.04 * 0.016 * 0.2).abs() < 1e-15,
            "{}",
            volume(&t)
        );
        let stl = to_stl("tine", &t);
        assert_eq!(stl.matches("facet normal").count(), 12);
    }

    #[test]
    fn sweep_span_is_the_frontal_width() {
        let tool = Tool::Sweep {
            span_m: 0.3,
            sweep_deg: 35.0,
            thickness_m: 0.01,
            shank_width_m: 0.03,
            height_m: 0.2,
        };
        let ys: Vec<f64> = tool.triangles().iter().flatten().map(|v| v.y).collect();
        let span = ys.iter().cloned().fold(f64::MIN, f64::max)
            - ys.iter().cloned().fold(f64::MAX, f64::min);
        // Wing tips at ±span/2, widened by the half-thickness projected on Y.
        assert!(
            (span - (0.3 + 0.01 * 35f64.to_radians().cos())).abs() < 1e-12,
            "{span}"
        );
    }
}
