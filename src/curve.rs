//! Force–overlap curves: the common output of the native drivers and of the
//! engine parsers. CSV columns `step,time_s,overlap_m,force_n,branch` (SI).

use std::path::Path;

use serde::Serialize;

use crate::contact::Branch;
use crate::error::{Error, Result};
use crate::pair::PairRun;

/// One point of a curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Step number.
    pub step: u64,
    /// Time [s].
    pub time_s: f64,
    /// Overlap [m].
    pub overlap_m: f64,
    /// Normal force [N], > 0 repulsive.
    pub force_n: f64,
    /// Branch (`None` when the producer does not report it, e.g. an engine).
    pub branch: Option<Branch>,
}

/// A force–overlap curve with its producer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// Who produced it (`rust`, `liggghts-3.8.0`, `yade-2023.02a`).
    pub producer: String,
    /// Points in time order.
    pub points: Vec<CurvePoint>,
}

/// CSV header of curve files.
pub const CSV_HEADER: &str = "step,time_s,overlap_m,force_n,branch";

impl Curve {
    /// The output points of a native run.
    pub fn from_run(run: &PairRun) -> Self {
        let points = run
            .output()
            .map(|s| CurvePoint {
                step: s.step,
                time_s: s.time_s,
                overlap_m: s.overlap_m,
                force_n: s.force_n,
                branch: Some(s.branch),
            })
            .collect();
        Curve {
            producer: "rust".into(),
            points,
        }
    }

    /// CSV text with full round-trip precision (`{:e}` of f64 is exact).
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(64 * self.points.len() + 64);
        s.push_str(CSV_HEADER);
        s.push('\n');
        for p in &self.points {
            let b = p.branch.map(|b| b.as_str()).unwrap_or("");
            s.push_str(&format!(
                "{},{:e},{:e},{:e},{}\n",
                p.step, p.time_s, p.overlap_m, p.force_n, b
            ));
        }
        s
    }

    /// Parses CSV text; errors name the file and line.
    pub fn from_csv(text: &str, file: &Path, producer: &str) -> Result<Self> {
        let bad =
            |line: usize, msg: String| Error::Invalid(format!("{}:{line}: {msg}", file.display()));
        let mut lines = text.lines().enumerate();
        match lines.next() {
            Some((_, h)) if h.trim() == CSV_HEADER => {}
            _ => return Err(bad(1, format!("expected header `{CSV_HEADER}`"))),
        }
        let mut points = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 5 {
                return Err(bad(i + 1, format!("expected 5 columns, found {}", f.len())));
            }
            let num = |k: usize, name: &str| -> Result<f64> {
                let v: f64 = f[k].trim().parse().map_err(|_| {
                    bad(i + 1, format!("column {name}: `{}` is not a number", f[k]))
                })?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad(
                        i + 1,
                        format!("column {name}: non-finite value `{}`", f[k]),
                    ))
                }
            };
            let step = f[0]
                .trim()
                .parse()
                .map_err(|_| bad(i + 1, format!("column step: `{}` is not an integer", f[0])))?;
            let branch =
                match f[4].trim() {
                    "" => None,
                    b => Some(Branch::parse(b).ok_or_else(|| {
                        bad(i + 1, format!("column branch: unknown branch `{b}`"))
                    })?),
                };
            points.push(CurvePoint {
                step,
                time_s: num(1, "time_s")?,
                overlap_m: num(2, "overlap_m")?,
                force_n: num(3, "force_n")?,
                branch,
            });
        }
        Ok(Curve {
            producer: producer.to_string(),
            points,
        })
    }

    /// Reads a curve CSV file.
    pub fn read(path: &Path, producer: &str) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Invalid(format!("{}: cannot read: {e}", path.display())))?;
        Self::from_csv(&text, path, producer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_is_exact() {
        let c = Curve {
            producer: "rust".into(),
            points: vec![CurvePoint {
                step: 3,
                time_s: 1.5e-7,
                overlap_m: 1.0 / 3.0 * 1e-5,
                force_n: -2.0 / 7.0,
                branch: Some(Branch::Adhesive),
            }],
        };
        let back = Curve::from_csv(&c.to_csv(), Path::new("x.csv"), "rust").unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn malformed_rows_name_the_line() {
        let e = Curve::from_csv(
            &format!("{CSV_HEADER}\n1,0,1e-6,NaN,loading\n"),
            Path::new("f.csv"),
            "x",
        )
        .unwrap_err();
        assert!(e.to_string().contains("f.csv:2"), "{e}");
    }
}
