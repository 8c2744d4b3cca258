//! Consistency of coding (level) tables, and recognition of the rotatable
//! axial distance among printed coded levels.
//!
//! A linear coding maps coded x to natural ξ = centre + step·x (Montgomery
//! §11.4). A level table such as the seed paper's Table 4 lists natural values
//! for several coded levels; they are consistent when they all lie on one line.

use super::DoeError;
use super::data::CsvTable;
use super::design::{Coding, rotatable_alpha};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One row of a level table that is off the line of the ±1 / 0 rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CodingMismatch {
    /// Column (factor) name.
    pub column: String,
    /// 1-based line in the file.
    pub line: u64,
    /// Coded level printed in the row.
    pub coded: f64,
    /// Natural value printed.
    pub printed: f64,
    /// Natural value the linear coding gives at that coded level.
    pub expected: f64,
    /// Coded level the printed natural value actually corresponds to.
    pub implied_coded: f64,
}

/// Result of checking one column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnCoding {
    /// Column name.
    pub column: String,
    /// The coding of the rows with |coded| ≤ 1 (least squares through them).
    pub coding: Coding,
    /// Rows off that line.
    pub mismatches: Vec<CodingMismatch>,
}

/// Check every natural-unit column of a level table (first column: coded
/// level; the others: natural values). The reference line is the
/// least-squares line through the rows with |coded| ≤ 1 (all rows if fewer
/// than two such); a row is off the line when it misses it by more than
/// `rel_tol`·|step|.
pub fn check_level_table(table: &CsvTable, rel_tol: f64) -> Result<Vec<ColumnCoding>, DoeError> {
    if table.headers.len() < 2 {
        return Err(DoeError::MissingColumn {
            path: table.path.clone(),
            column: "<natural-unit column>".into(),
            available: table.headers.join(", "),
        });
    }
    let coded = table.numeric_column(&table.headers[0])?;
    let mut out = Vec::new();
    for name in &table.headers[1..] {
        let nat = table.numeric_column(name)?;
        let mut idx: Vec<usize> = (0..coded.len())
            .filter(|&i| coded[i].abs() <= 1.0)
            .collect();
        if idx.len() < 2 {
            idx = (0..coded.len()).collect();
        }
        let m = idx.len() as f64;
        let xm = idx.iter().map(|&i| coded[i]).sum::<f64>() / m;
        let ym = idx.iter().map(|&i| nat[i]).sum::<f64>() / m;
        let sxx: f64 = idx.iter().map(|&i| (coded[i] - xm).powi(2)).sum();
        if sxx == 0.0 {
            return Err(DoeError::Csv {
                path: table.path.clone(),
                line: table.lines.first().copied().unwrap_or(1),
                message: "level table needs at least two distinct coded levels".into(),
            });
        }
        let sxy: f64 = idx.iter().map(|&i| (coded[i] - xm) * (nat[i] - ym)).sum();
        let step = sxy / sxx;
        let coding = Coding::new(ym - step * xm, step).map_err(|_| DoeError::Csv {
            path: table.path.clone(),
            line: table.lines.first().copied().unwrap_or(1),
            message: format!("column `{name}`: natural values do not change with the coded level"),
        })?;
        let mismatches = (0..coded.len())
            .filter_map(|i| {
                let expected = coding.to_natural(coded[i]);
                ((nat[i] - expected).abs() > rel_tol * step.abs()).then(|| CodingMismatch {
                    column: name.clone(),
                    line: table.lines[i],
                    coded: coded[i],
                    printed: nat[i],
                    expected,
                    implied_coded: coding.to_coded(nat[i]),
                })
            })
            .collect();
        out.push(ColumnCoding {
            column: name.clone(),
            coding,
            mismatches,
        });
    }
    Ok(out)
}

/// Read and check a level table file.
pub fn check_level_table_file(path: &Path) -> Result<Vec<ColumnCoding>, DoeError> {
    check_level_table(&CsvTable::read(path)?, 1e-3)
}

/// Replace printed rotatable axial levels (e.g. ±1.414 for k = 2) by the
/// exact α = (2^k)^{1/4}: a level is snapped when it is not 0 or ±1 and
/// differs from ±α by less than 5·10⁻⁴ (a value printed to three decimals).
/// Returns the number of cells changed. Only the first `k` columns are touched.
pub fn snap_rotatable_alpha(runs: &mut [Vec<f64>], k: usize) -> usize {
    let a = rotatable_alpha(k);
    let mut n = 0;
    for r in runs.iter_mut() {
        for v in r[..k].iter_mut() {
            if v.abs() != a && v.abs() != 1.0 && (v.abs() - a).abs() < 5e-4 {
                *v = a.copysign(*v);
                n += 1;
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn consistent_table_passes_and_inconsistent_is_flagged() {
        let good = "coded,a\n1.414,17.656\n1,16\n0,12\n-1,8\n-1.414,6.344\n";
        let t = CsvTable::parse(Path::new("good.csv"), good).unwrap();
        let r = check_level_table(&t, 1e-3).unwrap();
        assert!(r[0].mismatches.is_empty());
        assert_eq!(r[0].coding, Coding::new(12.0, 4.0).unwrap());
        let bad = "coded,a\n1.414,20\n1,16\n0,12\n-1,8\n-1.414,4\n";
        let t = CsvTable::parse(Path::new("bad.csv"), bad).unwrap();
        let r = check_level_table(&t, 1e-3).unwrap();
        assert_eq!(r[0].mismatches.len(), 2);
        assert_eq!(r[0].mismatches[0].line, 2);
        assert!((r[0].mismatches[0].implied_coded - 2.0).abs() < 1e-12);
    }

    #[test]
    fn snap() {
        let mut runs = vec![vec![1.414, -1.414], vec![1.0, 0.0], vec![1.5, 0.0]];
        assert_eq!(snap_rotatable_alpha(&mut runs, 2), 2);
        assert_eq!(runs[0][0], 2f64.sqrt());
        assert_eq!(runs[0][1], -(2f64.sqrt()));
        assert_eq!(runs[2][0], 1.5);
    }
}
