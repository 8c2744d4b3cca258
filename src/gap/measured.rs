//! The measured data set: one CSV of scalar rows, plus force–overlap curve files
//! referenced by name. Every error names the file, the line and the column.
//!
//! Columns (header required, order free, no quoting; `docs/gap.md`):
//! `test,condition_name,condition_value,quantity,value,unit,seed`, optional
//! `uncertainty` (one standard deviation, in `unit`; overrides the spread of the
//! replicates) and `curve` (a curve CSV `step,time_s,overlap_m,force_n,branch`,
//! path relative to the data file, or `liggghts-3.8.0:<case>`: the recorded
//! LIGGGHTS curve `reference/liggghts-3.8.0/<case>.csv` when present, otherwise
//! the `liggghts` variant of our law run on `fixtures/cases/<case>.toml` or
//! `fixtures/gap/contact/cases/<case>.toml`).
//!
//! Replicates are rows with the same (test, condition, quantity) and different
//! `seed`. Units are converted to SI once, here: values by [`unit_to_si`],
//! condition names by suffix (`_kmh` → `_m_s`, `_mm` → `_m`, `_mm_s` → `_m_s`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::curve::Curve;
use crate::error::Error;

/// A validation error of a data file: file, 1-based line and column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}:{line}:{column}: {message}", file.display())]
pub struct DataError {
    /// File.
    pub file: PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (0 when the whole line is meant).
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl From<DataError> for Error {
    fn from(e: DataError) -> Self {
        Error::Invalid(e.to_string())
    }
}

/// The columns a data file must have.
pub const REQUIRED_COLUMNS: [&str; 7] = [
    "test",
    "condition_name",
    "condition_value",
    "quantity",
    "value",
    "unit",
    "seed",
];
/// The optional columns.
pub const OPTIONAL_COLUMNS: [&str; 2] = ["uncertainty", "curve"];

/// A unit of a data file: factor to SI and the SI (or accepted) unit name.
/// Degrees and percent are kept as they are (angle and ratio, no factor).
pub fn unit_to_si(unit: &str) -> Option<(f64, &'static str)> {
    Some(match unit {
        "m" => (1.0, "m"),
        "mm" => (1e-3, "m"),
        "cm" => (1e-2, "m"),
        "um" => (1e-6, "m"),
        "N" => (1.0, "N"),
        "mN" => (1e-3, "N"),
        "kN" => (1e3, "N"),
        "s" => (1.0, "s"),
        "m/s" => (1.0, "m/s"),
        "mm/s" => (1e-3, "m/s"),
        "km/h" => (1.0 / 3.6, "m/s"),
        "Pa" => (1.0, "Pa"),
        "kPa" => (1e3, "Pa"),
        "J/m2" => (1.0, "J/m2"),
        "deg" => (1.0, "deg"),
        "pct" => (1.0, "pct"),
        "1" => (1.0, "1"),
        _ => return None,
    })
}

/// Known unit names (for messages).
pub const KNOWN_UNITS: &str =
    "m, mm, cm, um, N, mN, kN, s, m/s, mm/s, km/h, Pa, kPa, J/m2, deg, pct, 1";

/// A condition name converted to SI: (SI name, factor, original name).
/// `speed_kmh` → `speed_m_s` with factor 1/3.6 (exact, `units::kmh_to_m_s`).
pub fn condition_to_si(name: &str) -> (String, f64) {
    if let Some(stem) = name.strip_suffix("_kmh") {
        (format!("{stem}_m_s"), crate::units::kmh_to_m_s(1.0))
    } else if let Some(stem) = name.strip_suffix("_mm_s") {
        (format!("{stem}_m_s"), 1e-3)
    } else if let Some(stem) = name.strip_suffix("_mm") {
        (format!("{stem}_m"), crate::units::mm_to_m(1.0))
    } else {
        (name.to_string(), 1.0)
    }
}

/// The unit a condition name carries in the data file, for display
/// (`speed_kmh` → `km/h`, `rate_mm_s` → `mm/s`, `depth_mm` → `mm`, `x_m_s` → `m/s`,
/// `x_m` → `m`; otherwise the name itself).
pub fn condition_unit(file_name: &str) -> String {
    for (suffix, unit) in [
        ("_kmh", "km/h"),
        ("_mm_s", "mm/s"),
        ("_mm", "mm"),
        ("_m_s", "m/s"),
        ("_m", "m"),
        ("_s", "s"),
        ("_n", "N"),
    ] {
        if file_name.ends_with(suffix) {
            return unit.to_string();
        }
    }
    file_name.to_string()
}

/// A control input of an observation (SI).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Condition {
    /// SI name, e.g. `speed_m_s`.
    pub name: String,
    /// SI value.
    pub value: f64,
    /// Name in the data file, e.g. `speed_kmh`.
    pub file_name: String,
    /// SI value per file unit (1/3.6 for km/h), for display.
    pub factor: f64,
}

/// One replicate of an observation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Replicate {
    /// A scalar value (SI).
    Scalar(f64),
    /// A force–overlap curve (SI).
    Curve(Curve),
}

/// One observation: a (test, condition, quantity) with its replicates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// Test name (mapped to a simulation by the model).
    pub test: String,
    /// Control input, if any.
    pub condition: Option<Condition>,
    /// Quantity name.
    pub quantity: String,
    /// SI unit of the value.
    pub unit: String,
    /// SI per file unit of the value (1e-3 for mm), for display.
    pub unit_factor: f64,
    /// Unit in the data file.
    pub file_unit: String,
    /// (seed, value) replicates.
    pub replicates: Vec<(u64, Replicate)>,
    /// Stated standard uncertainty (SI), overriding the replicate spread.
    pub uncertainty: Option<f64>,
    /// First line of the observation in the data file.
    pub line: usize,
}

impl Observation {
    /// Whether the observation is a curve.
    pub fn is_curve(&self) -> bool {
        matches!(self.replicates.first(), Some((_, Replicate::Curve(_))))
    }

    /// Short label `test/quantity@condition=value`.
    pub fn label(&self) -> String {
        match &self.condition {
            Some(c) => format!(
                "{}/{}@{}={}",
                self.test,
                self.quantity,
                c.file_name,
                super::plain(c.value / c.factor, 6)
            ),
            None => format!("{}/{}", self.test, self.quantity),
        }
    }

    /// Scalar replicate values.
    pub fn scalars(&self) -> Vec<f64> {
        self.replicates
            .iter()
            .filter_map(|(_, r)| match r {
                Replicate::Scalar(v) => Some(*v),
                Replicate::Curve(_) => None,
            })
            .collect()
    }

    /// Curve replicates.
    pub fn curves(&self) -> Vec<&Curve> {
        self.replicates
            .iter()
            .filter_map(|(_, r)| match r {
                Replicate::Curve(c) => Some(c),
                Replicate::Scalar(_) => None,
            })
            .collect()
    }
}

/// A validated data set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredSet {
    /// File it came from.
    pub file: PathBuf,
    /// Observations in file order.
    pub observations: Vec<Observation>,
}

/// Where `liggghts-3.8.0:<case>` curves are looked up: the working directory,
/// else the source tree.
pub fn project_root() -> PathBuf {
    if Path::new("reference").is_dir() || Path::new("fixtures/cases").is_dir() {
        PathBuf::from(".")
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }
}

/// Resolves a `liggghts-3.8.0:<case>` curve: the recorded file when present,
/// else our `liggghts` variant on the fixture case `fixtures/cases/<case>.toml`
/// or `fixtures/gap/contact/cases/<case>.toml` (which must be a liggghts case).
pub fn liggghts_curve(root: &Path, case: &str) -> Result<Curve, Error> {
    let recorded = root.join(format!("reference/liggghts-3.8.0/{case}.csv"));
    if recorded.is_file() {
        return Curve::read(&recorded, "liggghts-3.8.0");
    }
    let shared = root.join(format!("fixtures/cases/{case}.toml"));
    let file = if shared.is_file() {
        shared
    } else {
        root.join(format!("fixtures/gap/contact/cases/{case}.toml"))
    };
    let c = crate::case::load(&file)?;
    let mut curve = Curve::from_run(&crate::pair::run(&c));
    curve.producer = "rust-liggghts-variant".into();
    Ok(curve)
}

/// Reads and validates a data file.
pub fn load(path: &Path) -> Result<MeasuredSet, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| DataError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        message: format!("cannot read: {e}"),
    })?;
    parse(&text, path)
}

struct Row {
    line: usize,
    test: String,
    condition: Option<Condition>,
    quantity: String,
    value: Replicate,
    unit: String,
    unit_factor: f64,
    file_unit: String,
    seed: u64,
    uncertainty: Option<f64>,
}

/// Parses and validates data text; `file` is used in messages and to resolve curves.
pub fn parse(text: &str, file: &Path) -> Result<MeasuredSet, Error> {
    let err = |line: usize, column: usize, message: String| DataError {
        file: file.to_path_buf(),
        line,
        column,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((hline, header)) = lines.next() else {
        return Err(err(1, 0, "empty file: expected a header".into()).into());
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    for (i, n) in names.iter().enumerate() {
        if !REQUIRED_COLUMNS.contains(n) && !OPTIONAL_COLUMNS.contains(n) {
            return Err(err(
                hline,
                i + 1,
                format!(
                    "unknown column `{n}` (columns: {}; optional: {})",
                    REQUIRED_COLUMNS.join(","),
                    OPTIONAL_COLUMNS.join(",")
                ),
            )
            .into());
        }
        if names[..i].contains(n) {
            return Err(err(hline, i + 1, format!("duplicate column `{n}`")).into());
        }
    }
    for r in REQUIRED_COLUMNS {
        if !names.contains(&r) {
            return Err(err(
                hline,
                names.len() + 1,
                format!("missing column `{r}` (header has: {})", names.join(",")),
            )
            .into());
        }
    }
    let col = |n: &str| names.iter().position(|c| *c == n);
    let base = file.parent().unwrap_or(Path::new("."));
    let root = project_root();
    let mut rows: Vec<Row> = Vec::new();
    for (line, raw) in lines {
        let f: Vec<&str> = raw.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            return Err(err(
                line,
                f.len().min(names.len()) + 1,
                format!("expected {} columns, found {}", names.len(), f.len()),
            )
            .into());
        }
        let get = |n: &str| col(n).map(|i| (i + 1, f[i]));
        let (ct, test) = get("test").expect("required");
        if test.is_empty() {
            return Err(err(line, ct, "column `test`: empty".into()).into());
        }
        let (cq, quantity) = get("quantity").expect("required");
        if quantity.is_empty() {
            return Err(err(line, cq, "column `quantity`: empty".into()).into());
        }
        let number = |c: usize, name: &str, s: &str| -> Result<f64, DataError> {
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(
                    line,
                    c,
                    format!("column `{name}`: `{s}` is not a finite number"),
                )),
            }
        };
        let (cu, unit) = get("unit").expect("required");
        let Some((unit_factor, si_unit)) = unit_to_si(unit) else {
            return Err(err(
                line,
                cu,
                format!("column `unit`: unknown unit `{unit}` (known: {KNOWN_UNITS})"),
            )
            .into());
        };
        let (cn, cname) = get("condition_name").expect("required");
        let (cv, cvalue) = get("condition_value").expect("required");
        let condition = match (cname.is_empty(), cvalue.is_empty()) {
            (true, true) => None,
            (false, false) => {
                let v = number(cv, "condition_value", cvalue)?;
                let (name, factor) = condition_to_si(cname);
                Some(Condition {
                    name,
                    value: v * factor,
                    file_name: cname.to_string(),
                    factor,
                })
            }
            (true, false) => {
                return Err(err(
                    line,
                    cn,
                    "column `condition_name`: empty but condition_value is given".into(),
                )
                .into());
            }
            (false, true) => {
                return Err(err(
                    line,
                    cv,
                    format!("column `condition_value`: empty for condition `{cname}`"),
                )
                .into());
            }
        };
        let (cs, seed) = get("seed").expect("required");
        let seed: u64 = seed.parse().map_err(|_| {
            err(
                line,
                cs,
                format!("column `seed`: `{seed}` is not a non-negative integer"),
            )
        })?;
        let uncertainty = match get("uncertainty") {
            Some((_, "")) | None => None,
            Some((c, s)) => {
                let u = number(c, "uncertainty", s)?;
                if u < 0.0 {
                    return Err(
                        err(line, c, format!("column `uncertainty`: {u} is negative")).into(),
                    );
                }
                Some(u * unit_factor)
            }
        };
        let (cval, value) = get("value").expect("required");
        let value = match get("curve") {
            Some((cc, c)) if !c.is_empty() => {
                if !value.is_empty() {
                    return Err(err(
                        line,
                        cval,
                        "column `value`: must be empty on a curve row".into(),
                    )
                    .into());
                }
                if si_unit != "N" {
                    return Err(err(
                        line,
                        cu,
                        format!("column `unit`: a force–overlap curve has unit N, not `{unit}`"),
                    )
                    .into());
                }
                let curve = match c.strip_prefix("liggghts-3.8.0:") {
                    Some(case) => liggghts_curve(&root, case),
                    None => Curve::read(&base.join(c), "measured"),
                }
                .map_err(|e| err(line, cc, format!("column `curve`: {e}")))?;
                if curve.points.len() < 2 {
                    return Err(err(
                        line,
                        cc,
                        format!("column `curve`: `{c}` has fewer than 2 points"),
                    )
                    .into());
                }
                Replicate::Curve(curve)
            }
            _ => Replicate::Scalar(number(cval, "value", value)? * unit_factor),
        };
        rows.push(Row {
            line,
            test: test.to_string(),
            condition,
            quantity: quantity.to_string(),
            value,
            unit: si_unit.to_string(),
            unit_factor,
            file_unit: unit.to_string(),
            seed,
            uncertainty,
        });
    }
    if rows.is_empty() {
        return Err(err(hline, 0, "no data rows".into()).into());
    }
    group(rows, file)
}

fn group(rows: Vec<Row>, file: &Path) -> Result<MeasuredSet, Error> {
    let err = |line: usize, column: usize, message: String| DataError {
        file: file.to_path_buf(),
        line,
        column,
        message,
    };
    let mut index: BTreeMap<(String, String, String), usize> = BTreeMap::new();
    let mut obs: Vec<Observation> = Vec::new();
    for r in rows {
        let ckey = r
            .condition
            .as_ref()
            .map(|c| format!("{}={:e}", c.name, c.value))
            .unwrap_or_default();
        let key = (r.test.clone(), ckey, r.quantity.clone());
        match index.get(&key) {
            Some(&i) => {
                let o = &mut obs[i];
                if o.file_unit != r.file_unit {
                    return Err(err(
                        r.line,
                        0,
                        format!(
                            "unit `{}` differs from `{}` on line {} for the same observation",
                            r.file_unit, o.file_unit, o.line
                        ),
                    )
                    .into());
                }
                if o.replicates.iter().any(|(s, _)| *s == r.seed) {
                    return Err(err(
                        r.line,
                        0,
                        format!(
                            "duplicate seed {} for {} (first on line {})",
                            r.seed,
                            o.label(),
                            o.line
                        ),
                    )
                    .into());
                }
                if o.is_curve() != matches!(r.value, Replicate::Curve(_)) {
                    return Err(err(
                        r.line,
                        0,
                        format!("mixes curve and scalar replicates (line {})", o.line),
                    )
                    .into());
                }
                if let (Some(a), Some(b)) = (o.uncertainty, r.uncertainty)
                    && a != b
                {
                    return Err(err(
                        r.line,
                        0,
                        format!(
                            "uncertainty differs from line {} for the same observation",
                            o.line
                        ),
                    )
                    .into());
                }
                o.uncertainty = o.uncertainty.or(r.uncertainty);
                o.replicates.push((r.seed, r.value));
            }
            None => {
                index.insert(key, obs.len());
                obs.push(Observation {
                    test: r.test,
                    condition: r.condition,
                    quantity: r.quantity,
                    unit: r.unit,
                    unit_factor: r.unit_factor,
                    file_unit: r.file_unit,
                    replicates: vec![(r.seed, r.value)],
                    uncertainty: r.uncertainty,
                    line: r.line,
                });
            }
        }
    }
    Ok(MeasuredSet {
        file: file.to_path_buf(),
        observations: obs,
    })
}

/// Writes a data set back in the data format (curves to `DIR/curves/<name>.csv`).
/// Values are written in SI with their SI unit; conditions with their file names.
pub fn write(set: &MeasuredSet, path: &Path) -> crate::error::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut s = String::from(
        "test,condition_name,condition_value,quantity,value,unit,seed,uncertainty,curve\n",
    );
    for (k, o) in set.observations.iter().enumerate() {
        let (cn, cv) = match &o.condition {
            Some(c) => (c.file_name.clone(), format!("{:e}", c.value / c.factor)),
            None => (String::new(), String::new()),
        };
        let u = o.uncertainty.map(|u| format!("{u:e}")).unwrap_or_default();
        for (seed, r) in &o.replicates {
            match r {
                Replicate::Scalar(v) => s.push_str(&format!(
                    "{},{cn},{cv},{},{v:e},{},{seed},{u},\n",
                    o.test, o.quantity, o.unit
                )),
                Replicate::Curve(c) => {
                    let name = format!("curves/obs{k}_seed{seed}.csv");
                    crate::io::write_atomic(&dir.join(&name), c.to_csv().as_bytes())?;
                    s.push_str(&format!(
                        "{},{cn},{cv},{},,{},{seed},{u},{name}\n",
                        o.test, o.quantity, o.unit
                    ));
                }
            }
        }
    }
    crate::io::write_atomic(path, s.as_bytes())
}
