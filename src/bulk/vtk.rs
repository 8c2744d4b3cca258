//! VTK output: one PolyData (`.vtp`, ASCII) file per frame and a `.pvd` index,
//! written by hand (VTK File Formats, Kitware, "XML PolyData" and "ParaView Data").

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::state::System;
use crate::error::Error;

/// A `.vtp` series with its `.pvd` index.
#[derive(Debug, Clone)]
pub struct VtkSeries {
    dir: PathBuf,
    stem: String,
    frames: Vec<(f64, String)>,
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(|e| Error::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

impl VtkSeries {
    /// A series `stem_000000.vtp`… in `dir` (created).
    pub fn new(dir: &Path, stem: &str) -> Result<Self, Error> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Output {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(Self {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            frames: Vec::new(),
        })
    }

    /// Writes one frame (positions, radius, velocity, angular velocity, species) and
    /// rewrites the index.
    pub fn frame(&mut self, sys: &System) -> Result<(), Error> {
        let name = format!("{}_{:06}.vtp", self.stem, self.frames.len());
        write(&self.dir.join(&name), &polydata(sys))?;
        self.frames.push((sys.time_s, name));
        let mut pvd = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f) in &self.frames {
            let _ = writeln!(
                pvd,
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>"
            );
        }
        pvd += "  </Collection>\n</VTKFile>\n";
        write(&self.dir.join(format!("{}.pvd", self.stem)), &pvd)
    }
}

/// The particles of `sys` as VTK XML PolyData (vertices).
pub fn polydata(sys: &System) -> String {
    let p = &sys.particles;
    let n = p.len();
    let mut s = String::with_capacity(200 * n + 1000);
    let _ = write!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <PolyData>\n    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n"
    );
    for x in &p.position {
        let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
    }
    s += "        </DataArray>\n      </Points>\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n        <DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";
    for r in &p.radius {
        let _ = writeln!(s, "{r:e}");
    }
    for (name, v) in [
        ("velocity", &p.velocity),
        ("angular_velocity", &p.angular_velocity),
    ] {
        let _ = writeln!(
            s,
            "        </DataArray>\n        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
        );
        for x in v.iter() {
            let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
        }
    }
    s += "        </DataArray>\n        <DataArray type=\"Int32\" Name=\"species\" format=\"ascii\">\n";
    for k in &p.species {
        let _ = writeln!(s, "{k}");
    }
    s += "        </DataArray>\n      </PointData>\n      <Verts>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for i in 0..n {
        let _ = writeln!(s, "{i}");
    }
    s += "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for i in 0..n {
        let _ = writeln!(s, "{}", i + 1);
    }
    s += "        </DataArray>\n      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    s
}
