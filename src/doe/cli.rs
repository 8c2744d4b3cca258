//! The `xcheck doe` subcommands. Each has a function returning a structured
//! result (usable from tests) and a `format_*` function for the text output;
//! [`run`] glues them together and prints.

use super::DoeError;
use super::anova::{
    AnovaOptions, AnovaRow, FitInput, FitModel, FitReport, SsType, anova, reduce_hierarchical,
};
use super::coding::{ColumnCoding, check_level_table_file, snap_rotatable_alpha};
use super::data::CsvTable;
use super::design::{
    CcdAlpha, Coding, Design, box_behnken, central_composite, plackett_burman, rotatable_alpha,
    write_csv_file,
};
use super::desirability::{
    Goal, Region, ResponseGoal, exact_target_solutions, optimize as optimize_d,
};
use super::model::{ModelKind, Term, model_terms, to_natural_polynomial};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Region of the optimisation, in coded units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum RegionKind {
    /// The rotatable circle ‖x‖ ≤ α.
    Circle,
    /// The axial square |x_i| ≤ α.
    Box,
    /// The factorial cube |x_i| ≤ 1.
    Cube,
}

/// Which design `xcheck doe design` builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
pub enum DesignKind {
    /// Plackett–Burman screening design.
    Pb,
    /// Central composite design.
    Ccd,
    /// Box–Behnken design.
    Bbd,
}

/// `xcheck doe …` subcommands.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum DoeCommand {
    /// Fit a polynomial model to a design CSV; print the ANOVA and equations.
    Fit {
        /// Design CSV (one row per run; other columns such as `run` are ignored).
        design: PathBuf,
        /// Factor columns (coded units), comma separated.
        #[arg(long, value_delimiter = ',', required = true)]
        factors: Vec<String>,
        /// Response column.
        #[arg(long)]
        response: String,
        /// Model.
        #[arg(long, value_enum, default_value = "quadratic")]
        model: ModelKind,
        /// Dummy (unassigned) columns to include as main effects.
        #[arg(long, value_delimiter = ',')]
        dummy: Vec<String>,
        /// Coding per factor: NAME=CENTRE:STEP (natural = centre + step·coded).
        #[arg(long, value_delimiter = ',')]
        coding: Vec<String>,
        /// Keep printed ±1.414-like levels as they are (no snapping to the rotatable α).
        #[arg(long)]
        no_alpha_snap: bool,
        /// Backward elimination with hierarchy at this significance level.
        #[arg(long)]
        reduce: Option<f64>,
        /// Sums of squares reported for the terms.
        #[arg(long, value_enum, default_value = "partial")]
        ss: SsType,
        /// Do not fit the centre-point curvature contrast.
        #[arg(long)]
        no_curvature: bool,
        /// Write the fitted model (with its coding) as JSON for `optimize`.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Find every desirability optimum and every exact target solution.
    Optimize {
        /// Fit JSON files, one per response.
        #[arg(required = true)]
        fits: Vec<PathBuf>,
        /// RESPONSE=VALUE target (repeatable).
        #[arg(long = "target")]
        targets: Vec<String>,
        /// Importance 1..5 per target, comma separated, in the order of --target.
        #[arg(long, value_delimiter = ',')]
        importance: Vec<u8>,
        /// Search region.
        #[arg(long, value_enum, default_value = "circle")]
        region: RegionKind,
        /// Confidence of the prediction intervals.
        #[arg(long, default_value_t = 0.95)]
        confidence: f64,
    },
    /// Compare the centre runs of two designs (all factors 0 = the same parameter
    /// point); exit 1 when they disagree beyond their pure error.
    CheckCentres {
        /// First design CSV.
        a: PathBuf,
        /// Second design CSV.
        b: PathBuf,
        /// Factor columns of A (comma-separated).
        #[arg(long, value_delimiter = ',')]
        factors_a: Vec<String>,
        /// Factor columns of B (comma-separated).
        #[arg(long, value_delimiter = ',')]
        factors_b: Vec<String>,
        /// Responses to compare (comma-separated).
        #[arg(long, value_delimiter = ',')]
        responses: Vec<String>,
        /// Significance level.
        #[arg(long, default_value_t = 0.05)]
        alpha: f64,
    },
    /// Check that a level (coding) table is linear; exit 1 when it is not.
    CheckCoding {
        /// Level table CSV: first column the coded level, then natural values.
        table: PathBuf,
    },
    /// Write a design as CSV.
    Design {
        /// Design family.
        #[arg(value_enum)]
        kind: DesignKind,
        /// Number of factors.
        #[arg(long)]
        factors: usize,
        /// Number of centre points.
        #[arg(long, default_value_t = 0)]
        centre: usize,
        /// Axial distance for a CCD.
        #[arg(long, value_enum, default_value = "rotatable")]
        alpha: CcdAlpha,
        /// Coding per factor x1..xK: NAME=CENTRE:STEP, adds natural-unit columns.
        #[arg(long, value_delimiter = ',')]
        coding: Vec<String>,
        /// Output CSV.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Parse `NAME=CENTRE:STEP` codings against the factor names.
pub fn parse_codings(
    specs: &[String],
    factors: &[String],
) -> Result<Vec<Option<Coding>>, DoeError> {
    let mut out = vec![None; factors.len()];
    for s in specs {
        let bad = || DoeError::bad_arg(format!("--coding {s}"), "expected NAME=CENTRE:STEP");
        let (name, rest) = s.split_once('=').ok_or_else(bad)?;
        let (c, st) = rest.split_once(':').ok_or_else(bad)?;
        let c: f64 = c.trim().parse().map_err(|_| bad())?;
        let st: f64 = st.trim().parse().map_err(|_| bad())?;
        let i = factors
            .iter()
            .position(|f| f == name.trim())
            .ok_or_else(|| DoeError::UnknownFactor {
                name: name.trim().into(),
                known: factors.join(", "),
            })?;
        out[i] = Some(Coding::new(c, st).map_err(|_| bad())?);
    }
    Ok(out)
}

/// Everything `fit` needs.
#[derive(Debug, Clone)]
pub struct FitRequest {
    /// Design CSV.
    pub design: PathBuf,
    /// Factor columns.
    pub factors: Vec<String>,
    /// Response column.
    pub response: String,
    /// Model.
    pub model: ModelKind,
    /// Dummy columns.
    pub dummy: Vec<String>,
    /// Codings `NAME=CENTRE:STEP`.
    pub coding: Vec<String>,
    /// Snap ±1.414-like levels to the rotatable α.
    pub alpha_snap: bool,
    /// Backward elimination level.
    pub reduce: Option<f64>,
    /// ANOVA options.
    pub options: AnovaOptions,
}

/// The result of `fit`.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// Input data (after α snapping).
    pub input: FitInput,
    /// ANOVA and coefficients.
    pub report: FitReport,
    /// The model for `optimize`.
    pub model: FitModel,
    /// Number of cells snapped to ±α (0 when none or disabled).
    pub snapped: usize,
    /// The rotatable α used for snapping.
    pub alpha: f64,
    /// Terms dropped by model reduction.
    pub dropped: Vec<Term>,
}

/// Read the factor, dummy and response columns of a design CSV.
pub fn load_input(
    path: &Path,
    factors: &[String],
    dummy: &[String],
    response: &str,
) -> Result<FitInput, DoeError> {
    let t = CsvTable::read(path)?;
    let mut cols = Vec::new();
    for name in factors.iter().chain(dummy) {
        cols.push(t.numeric_column(name)?);
    }
    let y = t.numeric_column(response)?;
    let runs = (0..y.len())
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect();
    Ok(FitInput {
        context: path.display().to_string(),
        var_names: factors.iter().chain(dummy).cloned().collect(),
        n_factors: factors.len(),
        runs,
        response: response.into(),
        y,
    })
}

/// `xcheck doe fit`: read, snap α, fit, optionally reduce.
pub fn fit(req: &FitRequest) -> Result<FitOutcome, DoeError> {
    if req.factors.is_empty() {
        return Err(DoeError::bad_arg("--factors", "need at least one factor"));
    }
    let coding = parse_codings(&req.coding, &req.factors)?;
    let mut input = load_input(&req.design, &req.factors, &req.dummy, &req.response)?;
    let k = req.factors.len();
    let alpha = rotatable_alpha(k);
    let snapped = if req.alpha_snap {
        snap_rotatable_alpha(&mut input.runs, k)
    } else {
        0
    };
    let terms = model_terms(k, req.dummy.len(), req.model);
    let (report, dropped) = match req.reduce {
        Some(a) => reduce_hierarchical(&input, &terms, a, req.options)?,
        None => (anova(&input, &terms, req.options)?, vec![]),
    };
    let model = FitModel::from_report(&report, &input, coding);
    Ok(FitOutcome {
        input,
        report,
        model,
        snapped,
        alpha,
        dropped,
    })
}

fn fmt_p(p: Option<f64>) -> String {
    match p {
        Some(p) if p < 0.0001 => "< 0.0001".into(),
        Some(p) => format!("{p:.4}"),
        None => String::new(),
    }
}

fn row_line(out: &mut String, r: &AnovaRow) {
    let ms = if r.df > 0 {
        format!("{:.4}", r.ms)
    } else {
        String::new()
    };
    let f = r.f.map(|f| format!("{f:.4}")).unwrap_or_default();
    let _ = writeln!(
        out,
        "{:<24} {:>14.4} {:>4} {:>14} {:>10} {:>9}",
        r.source,
        r.ss,
        r.df,
        ms,
        f,
        fmt_p(r.p)
    );
}

fn equation(names: &[String], pairs: &[(Term, f64)]) -> String {
    let mut s = String::new();
    for (i, (t, c)) in pairs.iter().enumerate() {
        let sign = if *c < 0.0 { "-" } else { "+" };
        let body = if t.is_intercept() {
            String::new()
        } else {
            format!(" {}", t.name(names))
        };
        if i == 0 {
            let _ = write!(s, "{c:.6}{body}");
        } else {
            let _ = write!(s, " {sign} {:.6}{body}", c.abs());
        }
    }
    s
}

/// Text of a fit: ANOVA table, fit statistics and the equations.
pub fn format_fit(o: &FitOutcome) -> String {
    let r = &o.report;
    let mut s = String::new();
    let _ = writeln!(s, "ANOVA for {} ({} runs)", r.response, r.n_runs);
    let _ = writeln!(
        s,
        "{:<24} {:>14} {:>4} {:>14} {:>10} {:>9}",
        "Source", "SS", "df", "MS", "F", "P"
    );
    row_line(&mut s, &r.model);
    for (j, t) in r.term_rows.iter().enumerate() {
        if r.terms[j + 1].powers[r.n_factors..].iter().any(|&p| p > 0) {
            let mut d = t.clone();
            d.source = format!("{} (dummy)", t.source);
            row_line(&mut s, &d);
        } else {
            row_line(&mut s, t);
        }
    }
    if let Some(c) = &r.curvature {
        row_line(&mut s, c);
    }
    row_line(&mut s, &r.residual);
    if let Some(l) = &r.lack_of_fit {
        row_line(&mut s, l);
    }
    if let Some(p) = &r.pure_error {
        row_line(&mut s, p);
    }
    row_line(&mut s, &r.total);
    let _ = writeln!(s);
    let _ = writeln!(s, "Std. dev.          {:.4}", r.mse.sqrt());
    let _ = writeln!(s, "R²                 {:.4}", r.r2);
    let _ = writeln!(s, "Adjusted R²        {:.4}", r.adj_r2);
    match (r.pred_r2, r.press) {
        (Some(p), Some(pr)) => {
            let _ = writeln!(s, "Predicted R²       {p:.4}   (PRESS {pr:.4})");
        }
        _ => {
            let _ = writeln!(s, "Predicted R²       undefined");
        }
    }
    if let Some(a) = r.adeq_precision {
        let _ = writeln!(s, "Adeq. precision    {a:.4}");
    }
    for n in &r.notes {
        let _ = writeln!(s, "note: {n}");
    }
    if !o.dropped.is_empty() {
        let d: Vec<String> = o.dropped.iter().map(|t| t.name(&r.var_names)).collect();
        let _ = writeln!(
            s,
            "dropped by backward elimination (hierarchy kept): {}",
            d.join(", ")
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "Coefficients (coded units):");
    for (j, t) in r.terms.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {:<24} {:>12.6}  se {:.6}",
            t.name(&r.var_names),
            r.coefficients[j],
            r.std_errors[j]
        );
    }
    let pairs: Vec<(Term, f64)> = r
        .terms
        .iter()
        .cloned()
        .zip(r.coefficients.iter().cloned())
        .collect();
    let _ = writeln!(s, "{} = {}", r.response, equation(&r.var_names, &pairs));
    let m = &o.model;
    if m.coding.iter().all(|c| c.is_some()) {
        let c: Vec<f64> = m
            .coding
            .iter()
            .map(|c| c.map_or(0.0, |c| c.centre))
            .collect();
        let st: Vec<f64> = m.coding.iter().map(|c| c.map_or(1.0, |c| c.step)).collect();
        let nat = to_natural_polynomial(&m.terms, &m.coefficients, &c, &st);
        let names: Vec<String> = m.factors.iter().map(|f| format!("{f}[natural]")).collect();
        let _ = writeln!(s, "Natural units:");
        let _ = writeln!(s, "{} = {}", r.response, equation(&names, &nat));
    }
    s
}

/// A point reported by `optimize`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointReport {
    /// Coded location.
    pub coded: Vec<f64>,
    /// Natural location (None for factors without coding).
    pub natural: Vec<Option<f64>>,
    /// Overall desirability.
    pub d: f64,
    /// Inside the rotatable circle ‖x‖ ≤ α.
    pub inside_circle: bool,
    /// Inside the axial square |x_i| ≤ α.
    pub inside_square: bool,
    /// (response, prediction, PI low, PI high).
    pub predictions: Vec<(String, f64, f64, f64)>,
}

/// The result of `optimize`.
#[derive(Debug, Clone)]
pub struct OptimizeOutcome {
    /// The models read.
    pub models: Vec<FitModel>,
    /// The goals used.
    pub goals: Vec<ResponseGoal>,
    /// Region searched.
    pub region: Region,
    /// Axial distance α (radius of the rotatable circle).
    pub alpha: f64,
    /// Confidence of the prediction intervals.
    pub confidence: f64,
    /// Every optimum with D within 1e-6 of the best.
    pub optima: Vec<PointReport>,
    /// Every real solution of "all responses on target" (two-factor, two-target case).
    pub exact: Vec<PointReport>,
    /// Why exact solutions are missing or incomplete, if they are.
    pub exact_note: Option<String>,
}

/// Read a fit JSON file.
pub fn read_fit_model(path: &Path) -> Result<FitModel, DoeError> {
    let text = std::fs::read_to_string(path).map_err(|source| DoeError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let m: FitModel = serde_json::from_str(&text).map_err(|e| DoeError::Json {
        path: path.to_path_buf(),
        line: e.line(),
        col: e.column(),
        message: e.to_string(),
    })?;
    let k = m.factors.len();
    let p = m.terms.len();
    let consistent = k > 0
        && p > 0
        && m.coefficients.len() == p
        && m.xtx_inv.len() == p
        && m.xtx_inv.iter().all(|r| r.len() == p)
        && m.terms.iter().all(|t| t.powers.len() == k)
        && m.coding.len() == k
        && m.mse.is_finite()
        && m.coefficients.iter().all(|c| c.is_finite());
    if !consistent {
        return Err(DoeError::Json {
            path: path.to_path_buf(),
            line: 0,
            col: 0,
            message: "inconsistent fit file: terms, coefficients, xtx_inv, factors and coding lengths disagree".into(),
        });
    }
    Ok(m)
}

/// Write a fit JSON file.
pub fn write_fit_model(m: &FitModel, path: &Path) -> Result<(), DoeError> {
    let text = serde_json::to_string_pretty(m).map_err(|e| DoeError::Json {
        path: path.to_path_buf(),
        line: 0,
        col: 0,
        message: e.to_string(),
    })?;
    std::fs::write(path, text + "\n").map_err(|source| DoeError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Build one point's report.
pub fn point_report(
    models: &[FitModel],
    goals: &[ResponseGoal],
    alpha: f64,
    x: &[f64],
    confidence: f64,
) -> PointReport {
    let m0 = &models[0];
    PointReport {
        coded: x.to_vec(),
        natural: x
            .iter()
            .zip(&m0.coding)
            .map(|(v, c)| c.map(|c| c.to_natural(*v)))
            .collect(),
        d: super::desirability::desirability_at(models, goals, x),
        inside_circle: Region::Circle { radius: alpha }.contains(x),
        inside_square: Region::Box { half: alpha }.contains(x),
        predictions: models
            .iter()
            .map(|m| {
                let y = m.predict(x);
                let (lo, hi) = m
                    .prediction_interval(x, confidence)
                    .unwrap_or((f64::NAN, f64::NAN));
                (m.response.clone(), y, lo, hi)
            })
            .collect(),
    }
}

/// `xcheck doe optimize` on models already loaded. `targets` are
/// (response name, target value); importance in the same order.
pub fn optimize_models(
    models: Vec<FitModel>,
    targets: &[(String, f64)],
    importance: &[u8],
    region: RegionKind,
    confidence: f64,
) -> Result<OptimizeOutcome, DoeError> {
    if models.is_empty() {
        return Err(DoeError::bad_arg("FIT.json", "need at least one fit file"));
    }
    let f0 = &models[0].factors;
    for m in &models[1..] {
        if &m.factors != f0 {
            return Err(DoeError::bad_arg(
                "FIT.json",
                format!(
                    "fit files disagree on the factors: {:?} vs {:?}",
                    f0, m.factors
                ),
            ));
        }
    }
    if !(importance.is_empty() || importance.len() == targets.len()) {
        return Err(DoeError::bad_arg(
            "--importance",
            "give one importance per --target",
        ));
    }
    if !(0.0 < confidence && confidence < 1.0) {
        return Err(DoeError::bad_arg("--confidence", "must lie in (0, 1)"));
    }
    let mut goals = Vec::new();
    for (i, (name, t)) in targets.iter().enumerate() {
        let mi = models
            .iter()
            .position(|m| &m.response == name)
            .ok_or_else(|| {
                DoeError::bad_arg(
                    format!("--target {name}={t}"),
                    format!(
                        "no fit file for response `{name}` (have: {})",
                        models
                            .iter()
                            .map(|m| m.response.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
        let r = importance.get(i).copied().unwrap_or(3);
        if !(1..=5).contains(&r) {
            return Err(DoeError::bad_arg(
                "--importance",
                format!("{r}: importance is 1..5"),
            ));
        }
        let m = &models[mi];
        let goal = Goal::target(m.y_min, *t, m.y_max).map_err(|_| {
            DoeError::bad_arg(
                format!("--target {name}={t}"),
                format!(
                    "target must lie inside the observed range [{}, {}]",
                    m.y_min, m.y_max
                ),
            )
        })?;
        goals.push(ResponseGoal {
            model: mi,
            goal,
            importance: r,
        });
    }
    if goals.is_empty() {
        return Err(DoeError::bad_arg(
            "--target",
            "give at least one RESPONSE=VALUE target",
        ));
    }
    let alpha = models.iter().map(|m| m.axial).fold(0.0, f64::max);
    let reg = match region {
        RegionKind::Circle => Region::Circle { radius: alpha },
        RegionKind::Box => Region::Box { half: alpha },
        RegionKind::Cube => Region::Box { half: 1.0 },
    };
    let optima = optimize_d(&models, &goals, reg, 1e-6)
        .iter()
        .map(|o| point_report(&models, &goals, alpha, &o.x, confidence))
        .collect();
    let tg: Vec<(usize, f64)> = goals
        .iter()
        .map(|g| match g.goal {
            Goal::Target { target, .. } => (g.model, target),
            _ => (g.model, f64::NAN),
        })
        .collect();
    let (exact, exact_note) = match exact_target_solutions(&models, &tg) {
        Ok((pts, degenerate)) => (
            pts.iter()
                .map(|x| point_report(&models, &goals, alpha, x, confidence))
                .collect(),
            degenerate.then(|| {
                "the two target curves share a component: infinitely many solutions".to_string()
            }),
        ),
        Err(e) => (vec![], Some(format!("no exact solutions computed: {e}"))),
    };
    Ok(OptimizeOutcome {
        models,
        goals,
        region: reg,
        alpha,
        confidence,
        optima,
        exact,
        exact_note,
    })
}

/// `xcheck doe optimize` from files and command-line strings.
pub fn optimize(
    fits: &[PathBuf],
    targets: &[String],
    importance: &[u8],
    region: RegionKind,
    confidence: f64,
) -> Result<OptimizeOutcome, DoeError> {
    let models = fits
        .iter()
        .map(|p| read_fit_model(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut tg = Vec::new();
    for t in targets {
        let bad = || DoeError::bad_arg(format!("--target {t}"), "expected RESPONSE=VALUE");
        let (n, v) = t.split_once('=').ok_or_else(bad)?;
        let v: f64 = v.trim().parse().map_err(|_| bad())?;
        if !v.is_finite() {
            return Err(bad());
        }
        tg.push((n.trim().to_string(), v));
    }
    optimize_models(models, &tg, importance, region, confidence)
}

fn point_lines(s: &mut String, o: &OptimizeOutcome, p: &PointReport, i: usize) {
    let f = &o.models[0].factors;
    let coded: Vec<String> = f
        .iter()
        .zip(&p.coded)
        .map(|(n, v)| format!("{n} = {v:.4}"))
        .collect();
    let _ = writeln!(s, "  #{i}: coded {}", coded.join(", "));
    let nat: Vec<String> = f
        .iter()
        .zip(&p.natural)
        .filter_map(|(n, v)| v.map(|v| format!("{n} = {v:.4}")))
        .collect();
    if !nat.is_empty() {
        let _ = writeln!(s, "      natural {}", nat.join(", "));
    }
    let _ = writeln!(
        s,
        "      D = {:.6}; inside rotatable circle (r = {:.4}): {}; inside axial square: {}",
        p.d,
        o.alpha,
        if p.inside_circle { "yes" } else { "no" },
        if p.inside_square { "yes" } else { "no" }
    );
    for (n, y, lo, hi) in &p.predictions {
        let _ = writeln!(
            s,
            "      {n} = {y:.4}  ({:.0}% PI {lo:.4} .. {hi:.4})",
            100.0 * o.confidence
        );
    }
}

/// Text of an optimisation.
pub fn format_optimize(o: &OptimizeOutcome) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Desirability optima (every optimum with D within 1e-6 of the best):"
    );
    if o.optima.is_empty() {
        let _ = writeln!(s, "  none: D = 0 everywhere in the region");
    }
    for (i, p) in o.optima.iter().enumerate() {
        point_lines(&mut s, o, p, i + 1);
    }
    let _ = writeln!(
        s,
        "Exact solutions of all responses = targets ({}):",
        o.exact.len()
    );
    for (i, p) in o.exact.iter().enumerate() {
        point_lines(&mut s, o, p, i + 1);
    }
    if let Some(n) = &o.exact_note {
        let _ = writeln!(s, "  note: {n}");
    }
    let inside = o.exact.iter().filter(|p| p.inside_circle).count();
    let _ = writeln!(
        s,
        "{inside} of {} exact solutions lie inside the rotatable circle",
        o.exact.len()
    );
    s
}

/// Text of a level-table check; the bool is true when consistent.
pub fn format_check_coding(path: &Path, cols: &[ColumnCoding]) -> (String, bool) {
    let mut s = String::new();
    let mut ok = true;
    for c in cols {
        let _ = writeln!(
            s,
            "{}: coding of the |coded| <= 1 rows: natural = {} + {} * coded",
            c.column, c.coding.centre, c.coding.step
        );
        for m in &c.mismatches {
            ok = false;
            let _ = writeln!(
                s,
                "{}:{}: column `{}`: coded {} is printed as {} but the linear coding gives {:.4}; {} is coded level {:.4} on that line",
                path.display(),
                m.line,
                m.column,
                m.coded,
                m.printed,
                m.expected,
                m.printed,
                m.implied_coded
            );
        }
    }
    let _ = writeln!(
        s,
        "{}",
        if ok {
            "level table is linear"
        } else {
            "level table is NOT linear (inconsistent coding)"
        }
    );
    (s, ok)
}

/// `xcheck doe design`: build the design.
pub fn make_design(
    kind: DesignKind,
    k: usize,
    centre: usize,
    alpha: CcdAlpha,
) -> Result<Design, DoeError> {
    match kind {
        DesignKind::Pb => plackett_burman(k, centre),
        DesignKind::Ccd => central_composite(k, centre, alpha),
        DesignKind::Bbd => box_behnken(k, centre),
    }
}

/// Run a subcommand, printing its output; Ok(exit code) — 0 ok, 1 an
/// inconsistent level table — or the error (exit code 2, see [`run_and_report`]).
pub fn run(cmd: &DoeCommand) -> Result<i32, DoeError> {
    match cmd {
        DoeCommand::Fit {
            design,
            factors,
            response,
            model,
            dummy,
            coding,
            no_alpha_snap,
            reduce,
            ss,
            no_curvature,
            json,
        } => {
            let req = FitRequest {
                design: design.clone(),
                factors: factors.clone(),
                response: response.clone(),
                model: *model,
                dummy: dummy.clone(),
                coding: coding.clone(),
                alpha_snap: !no_alpha_snap,
                reduce: *reduce,
                options: AnovaOptions {
                    ss_type: *ss,
                    curvature: !no_curvature,
                },
            };
            let o = fit(&req)?;
            if o.snapped > 0 {
                eprintln!(
                    "{}: {} coded levels within 5e-4 of ±{:.6} taken as the rotatable α = (2^{})^(1/4) exactly (--no-alpha-snap to keep them)",
                    design.display(),
                    o.snapped,
                    o.alpha,
                    factors.len()
                );
            }
            print!("{}", format_fit(&o));
            if let Some(j) = json {
                write_fit_model(&o.model, j)?;
            }
            Ok(0)
        }
        DoeCommand::Optimize {
            fits,
            targets,
            importance,
            region,
            confidence,
        } => {
            let o = optimize(fits, targets, importance, *region, *confidence)?;
            print!("{}", format_optimize(&o));
            Ok(0)
        }
        DoeCommand::CheckCentres {
            a,
            b,
            factors_a,
            factors_b,
            responses,
            alpha,
        } => {
            let rows =
                super::replicates::check_centres(a, factors_a, b, factors_b, responses, *alpha)?;
            print!("{}", super::replicates::format_centres(&rows));
            Ok(if rows.iter().any(|r| r.disagree) {
                1
            } else {
                0
            })
        }
        DoeCommand::CheckCoding { table } => {
            let cols = check_level_table_file(table)?;
            let (s, ok) = format_check_coding(table, &cols);
            print!("{s}");
            Ok(if ok { 0 } else { 1 })
        }
        DoeCommand::Design {
            kind,
            factors,
            centre,
            alpha,
            coding,
            out,
        } => {
            let d = make_design(*kind, *factors, *centre, *alpha)?;
            let cod = parse_codings(coding, &d.names[..d.n_factors])?;
            let mut all = cod;
            all.resize(d.names.len(), None);
            write_csv_file(&d, &all, out)?;
            println!(
                "wrote {} runs × {} columns to {}",
                d.runs.len(),
                d.names.len(),
                out.display()
            );
            Ok(0)
        }
    }
}

/// [`run`], printing an error to stderr and mapping it to exit code 2.
pub fn run_and_report(cmd: &DoeCommand) -> i32 {
    match run(cmd) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    #[derive(Parser, Debug)]
    struct Harness {
        #[command(subcommand)]
        cmd: DoeCommand,
    }

    #[test]
    fn clap_definitions_are_valid_and_parse_the_documented_forms() {
        Harness::command().debug_assert();
        let h = Harness::try_parse_from([
            "doe",
            "fit",
            "d.csv",
            "--factors",
            "A,B",
            "--response",
            "AOR_deg",
            "--model",
            "linear",
            "--dummy",
            "M8",
            "--coding",
            "A=12:4,B=0.45:0.125",
            "--no-alpha-snap",
            "--json",
            "f.json",
        ])
        .unwrap();
        match h.cmd {
            DoeCommand::Fit {
                factors,
                coding,
                no_alpha_snap,
                model,
                dummy,
                ..
            } => {
                assert_eq!(factors, ["A", "B"]);
                assert_eq!(coding.len(), 2);
                assert!(no_alpha_snap);
                assert_eq!(model, ModelKind::Linear);
                assert_eq!(dummy, ["M8"]);
            }
            other => panic!("{other:?}"),
        }
        let h = Harness::try_parse_from([
            "doe",
            "optimize",
            "a.json",
            "b.json",
            "--target",
            "AOR_deg=37.74",
            "--target",
            "axial_strain_pct=28.12",
            "--importance",
            "3,4",
            "--region",
            "box",
        ])
        .unwrap();
        match h.cmd {
            DoeCommand::Optimize {
                fits,
                targets,
                importance,
                region,
                ..
            } => {
                assert_eq!(fits.len(), 2);
                assert_eq!(targets.len(), 2);
                assert_eq!(importance, [3, 4]);
                assert_eq!(region, RegionKind::Box);
            }
            other => panic!("{other:?}"),
        }
        assert!(Harness::try_parse_from(["doe", "check-coding", "t.csv"]).is_ok());
        assert!(
            Harness::try_parse_from([
                "doe",
                "design",
                "ccd",
                "--factors",
                "3",
                "--centre",
                "6",
                "--alpha",
                "face",
                "--out",
                "o.csv"
            ])
            .is_ok()
        );
    }

    #[test]
    fn codings_parse_and_reject() {
        let f = vec!["A".to_string(), "B".to_string()];
        let c = parse_codings(&["B=0.45:0.125".into()], &f).unwrap();
        assert_eq!(c[0], None);
        assert_eq!(
            c[1],
            Some(Coding {
                centre: 0.45,
                step: 0.125
            })
        );
        assert!(parse_codings(&["B=0.45".into()], &f).is_err());
        assert!(parse_codings(&["B=0.45:0".into()], &f).is_err());
        assert!(matches!(
            parse_codings(&["Z=1:1".into()], &f),
            Err(DoeError::UnknownFactor { .. })
        ));
    }
}
