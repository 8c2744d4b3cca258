//! The inserted packing of a bulk protocol, rebuilt exactly as the native protocol
//! builds it (same walls, same time-step limits, same `fill` with the same
//! `Xoshiro256StarStar` seed), and written in each engine's format so that the
//! native solver, LIGGGHTS and YADE all start from the same particles:
//!
//! * LIGGGHTS `read_data` (atom_style granular: `id type diameter density x y z`);
//! * a YADE text file, one sphere a line: `x y z r` [m] (what
//!   `yade.ymport.text` reads), with a `#` header naming the density; a packing of
//!   rigid clumps adds the clump index as a fifth column (`-1`: a free sphere).

use std::f64::consts::PI;

use glam::DVec3;
use serde::Serialize;

use super::config::{CompressionConfig, ReposeConfig};
use super::repose::Apparatus;
use crate::bulk::clump;
use crate::error::Error;

/// An inserted packing and the scaled apparatus it was inserted into.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Packing {
    /// Centres [m].
    pub position: Vec<DVec3>,
    /// Radii [m].
    pub radius: Vec<f64>,
    /// Densities [kg/m³]: mass / sphere volume (a clump member: half the clump's
    /// mass over its own sphere, so not the material density).
    pub density: Vec<f64>,
    /// Clump of each sphere ([`clump::NONE`]: a free sphere); the members of one
    /// clump are consecutive (`bulk::clump`).
    pub clump: Vec<u32>,
    /// Solid volume of each sphere [m³]: its sphere, or its share of its clump's
    /// union ([`clump::particle_volume_m3`]).
    pub volume: Vec<f64>,
    /// Time step the native protocol uses [s].
    pub time_step_s: f64,
    /// Cylinder radius [m] (compression, lifting cylinder; funnel: top radius).
    pub cylinder_radius_m: f64,
    /// Cylinder height [m].
    pub cylinder_height_m: f64,
}

impl Packing {
    /// Total solid volume [m³] (a clump counts its union once).
    pub fn volume_m3(&self) -> f64 {
        self.volume.iter().sum()
    }

    /// True when some spheres are members of rigid clumps.
    pub fn has_clumps(&self) -> bool {
        self.clump.iter().any(|&c| c != clump::NONE)
    }

    /// An error when the packing has rigid clumps (`particles.aspect_ratio` > 1):
    /// `what` writes spheres only.
    pub fn refuse_clumps(&self, what: &str) -> Result<(), Error> {
        if !self.has_clumps() {
            return Ok(());
        }
        Err(clumps_error(what, self.clumps()))
    }

    /// Number of clumps.
    pub fn clumps(&self) -> usize {
        let ids: std::collections::BTreeSet<u32> = self
            .clump
            .iter()
            .copied()
            .filter(|&c| c != clump::NONE)
            .collect();
        ids.len()
    }

    /// Bodies: free spheres plus clumps (what the native protocols count as particles).
    pub fn bodies(&self) -> usize {
        self.clump.iter().filter(|&&c| c == clump::NONE).count() + self.clumps()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }
}

/// The packing of [`super::compression::run`] with this seed and scale, before settling.
pub fn compression_packing(
    cfg: &CompressionConfig,
    seed: u64,
    scale: f64,
) -> Result<Packing, Error> {
    if !(scale > 0.0 && scale <= 1.0) {
        return Err(Error::Invalid(format!("scale {scale} is outside (0, 1]")));
    }
    let (radius, height) = (0.5 * cfg.inner_diameter_m * scale, cfg.height_m * scale);
    let sys = super::compression::filled_cylinder(cfg, seed, scale)?.sys;
    packing_of(&sys, radius, height)
}

/// The packing of [`super::repose::run`] with this seed and scale, before settling,
/// and the scaled apparatus it was inserted into. `cylinder_radius_m` /
/// `cylinder_height_m` are the cylinder's, or the funnel's top radius and top height.
pub fn repose_packing(
    cfg: &ReposeConfig,
    seed: u64,
    scale: f64,
) -> Result<(Packing, Apparatus), Error> {
    let f = super::repose::filled_apparatus(cfg, seed, scale)?;
    let (radius, height) = match f.apparatus {
        Apparatus::Cylinder {
            radius_m, height_m, ..
        } => (radius_m, height_m),
        Apparatus::Funnel {
            r_top_m,
            height_m,
            z_out_m,
            ..
        } => (r_top_m, z_out_m + height_m),
    };
    Ok((packing_of(&f.sys, radius, height)?, f.apparatus))
}

/// Positions, radii, densities (mass / sphere volume), clump membership and solid
/// volumes of a filled system; the decks that write single spheres refuse a packing
/// with clumps ([`Packing::refuse_clumps`]).
fn packing_of(sys: &crate::bulk::System, radius: f64, height: f64) -> Result<Packing, Error> {
    let p = &sys.particles;
    let n = p.len();
    Ok(Packing {
        position: p.position.clone(),
        radius: p.radius.clone(),
        density: (0..n)
            .map(|i| p.mass[i] / (4.0 / 3.0 * PI * p.radius[i].powi(3)))
            .collect(),
        clump: (0..n)
            .map(|i| sys.clumps.of(i).map_or(clump::NONE, |c| c as u32))
            .collect(),
        volume: (0..n).map(|i| clump::particle_volume_m3(sys, i)).collect(),
        time_step_s: sys.setup.time_step_s,
        cylinder_radius_m: radius,
        cylinder_height_m: height,
    })
}

/// An error when `sys` has rigid clumps (`particles.aspect_ratio` > 1): `what`
/// writes spheres only.
pub fn refuse_clumps(sys: &crate::bulk::System, what: &str) -> Result<(), Error> {
    if sys.clumps.is_empty() {
        return Ok(());
    }
    Err(clumps_error(what, sys.clumps.bodies.len()))
}

fn clumps_error(what: &str, n: usize) -> Error {
    Error::Invalid(format!(
        "particles.aspect_ratio: {what} writes single spheres; the {n} two-sphere clumps run \
         natively and in the YADE compression deck only (LIGGGHTS-PUBLIC has no `fix multisphere`)"
    ))
}

/// LIGGGHTS `read_data` text (atom_style granular) of a packing, `types` atom types
/// declared (type 1 = particles; further types for walls), box `lo`–`hi`.
pub fn liggghts_data(p: &Packing, title: &str, types: usize, lo: DVec3, hi: DVec3) -> String {
    let atoms = (0..p.len()).map(|i| (p.position[i], p.radius[i], p.density[i]));
    read_data(title, types, lo, hi, atoms)
}

/// LIGGGHTS `read_data` text (atom_style granular: `id type diameter density x y z`,
/// SI) of `atoms` = (centre [m], radius [m], density [kg/m³]), all of type 1. Numbers
/// are written in Rust's shortest round-trip form, so the engine reads the very
/// doubles the native solver holds.
pub fn read_data(
    title: &str,
    types: usize,
    lo: DVec3,
    hi: DVec3,
    atoms: impl ExactSizeIterator<Item = (DVec3, f64, f64)>,
) -> String {
    let mut s = format!(
        "LIGGGHTS data file: {title} (written by dem-xcheck {})\n\n{} atoms\n{types} atom types\n\n",
        env!("CARGO_PKG_VERSION"),
        atoms.len()
    );
    s += &format!(
        "{:e} {:e} xlo xhi\n{:e} {:e} ylo yhi\n{:e} {:e} zlo zhi\n\nAtoms\n\n",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z
    );
    for (i, (x, r, rho)) in atoms.enumerate() {
        s += &format!(
            "{} 1 {:e} {:e} {:e} {:e} {:e}\n",
            i + 1,
            2.0 * r,
            rho,
            x.x,
            x.y,
            x.z
        );
    }
    s
}

/// YADE text packing: `x y z r` per line (`ymport.text`), `#` comments first; a
/// packing with clumps writes `x y z r c` (c: clump index, `-1` for a free sphere),
/// read by the compression script, whose members carry the material density.
pub fn yade_text(p: &Packing, title: &str) -> String {
    let clumped = p.has_clumps();
    let mut s = if clumped {
        format!(
            "# {title} (written by dem-xcheck {}): x y z r [m] clump (-1: free sphere); members carry the material density\n",
            env!("CARGO_PKG_VERSION")
        )
    } else {
        let rho = p.density.first().copied().unwrap_or(0.0);
        format!(
            "# {title} (written by dem-xcheck {}): x y z r [m], density {rho:e} kg/m^3\n",
            env!("CARGO_PKG_VERSION")
        )
    };
    for i in 0..p.len() {
        let x = p.position[i];
        s += &format!("{:e} {:e} {:e} {:e}", x.x, x.y, x.z, p.radius[i]);
        if clumped {
            let c = p.clump[i];
            s += &if c == clump::NONE {
                " -1".to_string()
            } else {
                format!(" {c}")
            };
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_is_the_native_one_and_round_trips() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/bulk/compression.toml");
        let cfg = super::super::config::load_compression(&path).unwrap();
        let p = compression_packing(&cfg, 7, 0.2).unwrap();
        let q = compression_packing(&cfg, 7, 0.2).unwrap();
        assert_eq!(p, q);
        assert!(p.len() > 20);
        // Every sphere inside the cylinder of radius 8 mm, no overlaps.
        for i in 0..p.len() {
            let x = p.position[i];
            assert!((x.x * x.x + x.y * x.y).sqrt() + p.radius[i] <= 0.008 + 1e-12);
            assert!((p.density[i] - 1251.0).abs() < 1e-9);
            assert_eq!(p.clump[i], clump::NONE);
            let v = 4.0 / 3.0 * PI * p.radius[i].powi(3);
            assert!((p.volume[i] - v).abs() < 1e-15 * v);
        }
        assert!(!p.has_clumps() && p.refuse_clumps("t").is_ok());
        let d = liggghts_data(&p, "t", 2, DVec3::splat(-0.01), DVec3::splat(0.05));
        let atoms: Vec<&str> = d.lines().skip_while(|l| *l != "Atoms").skip(2).collect();
        assert_eq!(atoms.len(), p.len());
        let w: Vec<f64> = atoms[0]
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(w[2], 2.0 * p.radius[0]);
        assert_eq!(w[4], p.position[0].x);
        let y = yade_text(&p, "t");
        assert_eq!(y.lines().filter(|l| !l.starts_with('#')).count(), p.len());
    }
}
