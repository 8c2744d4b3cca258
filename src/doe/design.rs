//! Experimental designs in coded units, and the linear coding between coded
//! and natural units.
//!
//! Sources: Plackett & Burman (1946), *Biometrika* 33, 305–325 (cyclic
//! generators for N = 8, 12, 16, 20, 24); Box & Wilson (1951) and Montgomery,
//! *Design and Analysis of Experiments*, §11.4 (central composite designs,
//! rotatable α = (2^k)^{1/4}); Box & Behnken (1960), *Technometrics* 2, 455–475.

use super::DoeError;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// A design: runs × factors, in coded units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Design {
    /// Column names (factors first, then any dummy columns).
    pub names: Vec<String>,
    /// Number of leading columns that are real factors; the rest are dummies.
    pub n_factors: usize,
    /// Runs, each a row of coded levels.
    pub runs: Vec<Vec<f64>>,
}

/// Plackett–Burman cyclic generators (first row), Plackett & Burman (1946),
/// as tabulated e.g. in Montgomery §8.7 / NIST e-Handbook §5.3.3.5.
/// `true` = +1. The design is the N−1 cyclic shifts of this row plus a row of −1.
pub fn pb_generator(n_runs: usize) -> Option<&'static str> {
    match n_runs {
        8 => Some("+++-+--"),
        12 => Some("++-+++---+-"),
        16 => Some("++++-+-++--+---"),
        20 => Some("++--++++-+-+----++-"),
        24 => Some("+++++-+-++--++--+-+----"),
        _ => None,
    }
}

/// The full N-run Plackett–Burman matrix (N × (N−1)) built from the cyclic
/// generator: row i (0-based, i < N−1) has entry `g[(j − i) mod (N−1)]` in
/// column j, the last row is all −1 (Plackett & Burman 1946).
pub fn plackett_burman_matrix(n_runs: usize) -> Result<Vec<Vec<f64>>, DoeError> {
    let g = pb_generator(n_runs).ok_or_else(|| {
        DoeError::bad_arg(
            "runs",
            format!("no Plackett–Burman generator for {n_runs} runs (have 8, 12, 16, 20, 24)"),
        )
    })?;
    let g: Vec<f64> = g
        .chars()
        .map(|c| if c == '+' { 1.0 } else { -1.0 })
        .collect();
    let m = g.len();
    let mut rows = Vec::with_capacity(n_runs);
    for i in 0..m {
        rows.push((0..m).map(|j| g[(j + m - i) % m]).collect());
    }
    rows.push(vec![-1.0; m]);
    Ok(rows)
}

/// A Plackett–Burman screening design for `k` factors: the smallest N ∈
/// {8, 12, 16, 20, 24} with N − 1 ≥ k; the unassigned columns are kept as
/// dummy columns `D1, D2, …`; `centre` centre runs are appended.
pub fn plackett_burman(k: usize, centre: usize) -> Result<Design, DoeError> {
    if k == 0 {
        return Err(DoeError::bad_arg("factors", "need at least one factor"));
    }
    let n = [8usize, 12, 16, 20, 24]
        .into_iter()
        .find(|&n| n > k)
        .ok_or_else(|| {
            DoeError::bad_arg("factors", format!("{k} factors: at most 23 supported"))
        })?;
    let mut runs = plackett_burman_matrix(n)?;
    let m = n - 1;
    runs.extend(std::iter::repeat_n(vec![0.0; m], centre));
    let mut names: Vec<String> = (1..=k).map(|i| format!("x{i}")).collect();
    names.extend((1..=m - k).map(|i| format!("D{i}")));
    Ok(Design {
        names,
        n_factors: k,
        runs,
    })
}

/// How the axial distance of a central composite design is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum CcdAlpha {
    /// Rotatable: α = (2^k)^{1/4} (Box & Hunter 1957; Montgomery eq. 11.22).
    Rotatable,
    /// Face-centred: α = 1.
    Face,
    /// Inscribed: axial points at ±1, factorial points at ±1/α_rotatable.
    Inscribed,
}

/// Rotatable axial distance α = (n_F)^{1/4} with n_F = 2^k factorial runs
/// (Montgomery, *Design and Analysis of Experiments*, eq. 11.22).
pub fn rotatable_alpha(k: usize) -> f64 {
    (2f64.powi(k as i32)).powf(0.25)
}

/// Full 2^k factorial in standard (Yates) order, coded ±1.
pub fn full_factorial(k: usize) -> Vec<Vec<f64>> {
    (0..(1usize << k))
        .map(|r| {
            (0..k)
                .map(|j| if (r >> j) & 1 == 1 { 1.0 } else { -1.0 })
                .collect()
        })
        .collect()
}

/// Central composite design: 2^k factorial points, 2k axial points at ±α,
/// then `centre` centre points (Montgomery §11.4.2).
pub fn central_composite(k: usize, centre: usize, alpha: CcdAlpha) -> Result<Design, DoeError> {
    if !(2..=8).contains(&k) {
        return Err(DoeError::bad_arg(
            "factors",
            "CCD: 2 to 8 factors supported",
        ));
    }
    let ar = rotatable_alpha(k);
    let (fscale, a) = match alpha {
        CcdAlpha::Rotatable => (1.0, ar),
        CcdAlpha::Face => (1.0, 1.0),
        CcdAlpha::Inscribed => (1.0 / ar, 1.0),
    };
    let mut runs: Vec<Vec<f64>> = full_factorial(k)
        .into_iter()
        .map(|r| r.into_iter().map(|v| v * fscale).collect())
        .collect();
    for j in 0..k {
        for s in [-1.0, 1.0] {
            let mut r = vec![0.0; k];
            r[j] = s * a;
            runs.push(r);
        }
    }
    runs.extend(std::iter::repeat_n(vec![0.0; k], centre));
    Ok(Design {
        names: (1..=k).map(|i| format!("x{i}")).collect(),
        n_factors: k,
        runs,
    })
}

/// Box–Behnken design for k = 3, 4, 5: for every pair of factors the 2²
/// factorial at ±1 with the other factors at 0 (Box & Behnken 1960, designs
/// 1–3: 12, 24, 40 runs), then `centre` centre points.
pub fn box_behnken(k: usize, centre: usize) -> Result<Design, DoeError> {
    if !(3..=5).contains(&k) {
        return Err(DoeError::bad_arg(
            "factors",
            "Box–Behnken: 3 to 5 factors supported",
        ));
    }
    let mut runs = Vec::new();
    for i in 0..k {
        for j in i + 1..k {
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                let mut r = vec![0.0; k];
                r[i] = a;
                r[j] = b;
                runs.push(r);
            }
        }
    }
    runs.extend(std::iter::repeat_n(vec![0.0; k], centre));
    Ok(Design {
        names: (1..=k).map(|i| format!("x{i}")).collect(),
        n_factors: k,
        runs,
    })
}

/// Linear coding of one factor: natural = centre + step · coded
/// (Montgomery §11.4: x = (ξ − centre)/half-range).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coding {
    /// Natural value at coded 0.
    pub centre: f64,
    /// Natural change per coded unit (half-range of the ±1 levels).
    pub step: f64,
}

impl Coding {
    /// Build a coding; `step` must be finite and non-zero.
    pub fn new(centre: f64, step: f64) -> Result<Self, DoeError> {
        if !centre.is_finite() || !step.is_finite() || step == 0.0 {
            return Err(DoeError::bad_arg(
                "coding",
                format!("centre {centre} and step {step}: need finite values and a non-zero step"),
            ));
        }
        Ok(Coding { centre, step })
    }
    /// Coded → natural.
    pub fn to_natural(&self, coded: f64) -> f64 {
        self.centre + self.step * coded
    }
    /// Natural → coded.
    pub fn to_coded(&self, natural: f64) -> f64 {
        (natural - self.centre) / self.step
    }
}

/// Write a design as CSV: `run`, the coded columns, and, for every factor
/// with a coding, a natural-unit column `<name>_natural`.
pub fn write_csv(
    design: &Design,
    codings: &[Option<Coding>],
    out: &mut dyn Write,
) -> std::io::Result<()> {
    let mut header = vec!["run".to_string()];
    header.extend(design.names.iter().cloned());
    for (i, c) in codings.iter().enumerate() {
        if c.is_some() {
            header.push(format!("{}_natural", design.names[i]));
        }
    }
    writeln!(out, "{}", header.join(","))?;
    for (r, run) in design.runs.iter().enumerate() {
        let mut cells = vec![(r + 1).to_string()];
        cells.extend(run.iter().map(|v| fmt_num(*v)));
        for (i, c) in codings.iter().enumerate() {
            if let Some(c) = c {
                cells.push(fmt_num(c.to_natural(run[i])));
            }
        }
        writeln!(out, "{}", cells.join(","))?;
    }
    Ok(())
}

/// Write a design CSV to a file.
pub fn write_csv_file(
    design: &Design,
    codings: &[Option<Coding>],
    path: &Path,
) -> Result<(), DoeError> {
    let io = |source| DoeError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = std::fs::File::create(path).map_err(io)?;
    write_csv(design, codings, &mut f).map_err(io)
}

fn fmt_num(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    let s = format!("{v:.10}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pb_columns_are_balanced_and_orthogonal() {
        for n in [8, 12, 16, 20, 24] {
            let m = plackett_burman_matrix(n).unwrap();
            assert_eq!(m.len(), n);
            for a in 0..n - 1 {
                let s: f64 = m.iter().map(|r| r[a]).sum();
                assert_eq!(s, 0.0, "N={n} column {a} not balanced");
                for b in a + 1..n - 1 {
                    let d: f64 = m.iter().map(|r| r[a] * r[b]).sum();
                    assert_eq!(d, 0.0, "N={n} columns {a},{b} not orthogonal");
                }
            }
        }
    }

    #[test]
    fn pb12_first_rows_match_seed_paper_table2() {
        // Seed paper Table 2, runs 1 and 2, columns M1..M8.
        let m = plackett_burman_matrix(12).unwrap();
        assert_eq!(&m[0][..8], &[1., 1., -1., 1., 1., 1., -1., -1.]);
        assert_eq!(&m[1][..8], &[-1., 1., 1., -1., 1., 1., 1., -1.]);
        assert_eq!(m[11], vec![-1.0; 11]);
    }

    #[test]
    // The published table values are the point of the test, not the constants.
    #[allow(clippy::approx_constant)]
    fn ccd_alpha_values() {
        // Montgomery Table 11.x: 1.414, 1.682, 2.000 for k = 2, 3, 4.
        assert!((rotatable_alpha(2) - 1.4142).abs() < 5e-5);
        assert!((rotatable_alpha(3) - 1.6818).abs() < 5e-5);
        assert!((rotatable_alpha(4) - 2.0).abs() < 1e-12);
        let d = central_composite(2, 5, CcdAlpha::Rotatable).unwrap();
        assert_eq!(d.runs.len(), 4 + 4 + 5);
        let d = central_composite(3, 0, CcdAlpha::Inscribed).unwrap();
        let max = d.runs.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!((max - 1.0).abs() < 1e-12);
        assert!((d.runs[0][0].abs() - 1.0 / 1.6818).abs() < 1e-4);
        let d = central_composite(3, 0, CcdAlpha::Face).unwrap();
        assert_eq!(d.runs[8], vec![-1.0, 0.0, 0.0]);
    }

    #[test]
    fn box_behnken_run_counts() {
        assert_eq!(box_behnken(3, 3).unwrap().runs.len(), 12 + 3);
        assert_eq!(box_behnken(4, 0).unwrap().runs.len(), 24);
        assert_eq!(box_behnken(5, 0).unwrap().runs.len(), 40);
        assert!(box_behnken(2, 0).is_err());
    }

    #[test]
    fn coding_round_trip() {
        let c = Coding::new(12.0, 4.0).unwrap();
        assert_eq!(c.to_natural(-1.0), 8.0);
        assert_eq!(c.to_natural(1.0), 16.0);
        for v in [-1.7, 0.0, 0.3, 2.0] {
            assert!((c.to_coded(c.to_natural(v)) - v).abs() < 1e-14);
        }
        assert!(Coding::new(1.0, 0.0).is_err());
    }

    #[test]
    fn pb_design_has_dummies() {
        let d = plackett_burman(7, 1).unwrap();
        assert_eq!(d.runs.len(), 9);
        assert_eq!(d.names.len(), 7);
        let d = plackett_burman(8, 1).unwrap();
        assert_eq!(d.runs.len(), 13);
        assert_eq!(d.names[8], "D1");
    }
}
