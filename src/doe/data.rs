//! CSV input: a numeric table whose errors name the file, line and column.

use super::DoeError;
use std::path::{Path, PathBuf};

/// A CSV file read as text, with the line number of every record kept for
/// error messages.
#[derive(Debug, Clone)]
pub struct CsvTable {
    /// The file the table came from.
    pub path: PathBuf,
    /// Header names, trimmed.
    pub headers: Vec<String>,
    /// Records (cells trimmed), one per data row.
    pub rows: Vec<Vec<String>>,
    /// 1-based line number of each record.
    pub lines: Vec<u64>,
}

impl CsvTable {
    /// Read a CSV file with a header line.
    pub fn read(path: &Path) -> Result<Self, DoeError> {
        let text = std::fs::read_to_string(path).map_err(|source| DoeError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Parse CSV text (`path` is used only in error messages).
    pub fn parse(path: &Path, text: &str) -> Result<Self, DoeError> {
        let csv_err = |e: csv::Error| DoeError::Csv {
            path: path.to_path_buf(),
            line: e.position().map(|p| p.line()).unwrap_or(0),
            message: e.to_string(),
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers: Vec<String> = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(csv_err)?;
            let line = rec.position().map(|p| p.line()).unwrap_or(0);
            if rec.iter().all(|c| c.is_empty()) {
                continue;
            }
            lines.push(line);
            rows.push(rec.iter().map(|s| s.to_string()).collect());
        }
        Ok(CsvTable {
            path: path.to_path_buf(),
            headers,
            rows,
            lines,
        })
    }

    /// Index of a column, or a [`DoeError::MissingColumn`].
    pub fn column_index(&self, name: &str) -> Result<usize, DoeError> {
        self.headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| DoeError::MissingColumn {
                path: self.path.clone(),
                column: name.to_string(),
                available: self.headers.join(", "),
            })
    }

    /// A column parsed as finite numbers.
    pub fn numeric_column(&self, name: &str) -> Result<Vec<f64>, DoeError> {
        let j = self.column_index(name)?;
        self.rows
            .iter()
            .zip(&self.lines)
            .map(|(r, &line)| {
                let cell = r.get(j).map(String::as_str).unwrap_or("");
                match cell.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(DoeError::NonNumeric {
                        path: self.path.clone(),
                        line,
                        col: j + 1,
                        column: name.to_string(),
                        value: cell.to_string(),
                    }),
                }
            })
            .collect()
    }
}
