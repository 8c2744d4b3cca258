//! STL triangle meshes (ASCII or binary), for mesh walls (funnel, tillage tool).

use std::path::Path;

use glam::DVec3;

use crate::error::CaseError;

/// Reads an STL file; vertex coordinates are multiplied by `unit_m` (1 for metres,
/// 1e-3 for a file in millimetres).
pub fn read(path: &Path, unit_m: f64) -> Result<Vec<[DVec3; 3]>, CaseError> {
    let bytes = std::fs::read(path).map_err(|e| CaseError::Io {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    parse(&bytes, unit_m).map_err(|message| CaseError::Syntax {
        file: path.to_path_buf(),
        line: 0,
        message,
    })
}

/// Parses STL bytes (binary when the size matches 84 + 50·count, else ASCII).
pub fn parse(bytes: &[u8], unit_m: f64) -> Result<Vec<[DVec3; 3]>, String> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            let f = |o: usize| {
                f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64
            };
            return Ok((0..n)
                .map(|k| {
                    let o = 84 + 50 * k + 12;
                    let v = |m: usize| {
                        DVec3::new(f(o + 12 * m), f(o + 12 * m + 4), f(o + 12 * m + 8)) * unit_m
                    };
                    [v(0), v(1), v(2)]
                })
                .collect());
        }
    }
    let text = std::str::from_utf8(bytes)
        .map_err(|_| "neither binary STL nor UTF-8 ASCII STL".to_string())?;
    let mut tris = Vec::new();
    let mut cur = Vec::with_capacity(3);
    for (no, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        if w.next() == Some("vertex") {
            let xyz: Result<Vec<f64>, _> = w.take(3).map(str::parse::<f64>).collect();
            let xyz = xyz.map_err(|e| format!("line {}: bad vertex: {e}", no + 1))?;
            if xyz.len() != 3 {
                return Err(format!("line {}: a vertex needs 3 coordinates", no + 1));
            }
            cur.push(DVec3::new(xyz[0], xyz[1], xyz[2]) * unit_m);
            if cur.len() == 3 {
                tris.push([cur[0], cur[1], cur[2]]);
                cur.clear();
            }
        }
    }
    if tris.is_empty() {
        return Err("no triangles".into());
    }
    Ok(tris)
}

/// Writes triangles as ASCII STL (used to export generated funnels).
pub fn to_ascii(name: &str, tris: &[[DVec3; 3]]) -> String {
    let mut s = format!("solid {name}\n");
    for t in tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        s += &format!(
            " facet normal {:e} {:e} {:e}\n  outer loop\n",
            n.x, n.y, n.z
        );
        for v in t {
            s += &format!("   vertex {:e} {:e} {:e}\n", v.x, v.y, v.z);
        }
        s += "  endloop\n endfacet\n";
    }
    s + &format!("endsolid {name}\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_round_trip() {
        let t = vec![[DVec3::ZERO, DVec3::X, DVec3::Y]];
        let back = parse(to_ascii("p", &t).as_bytes(), 1.0).unwrap();
        assert_eq!(back, t);
    }
}
