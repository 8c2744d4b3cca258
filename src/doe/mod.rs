//! Design of experiments: designs, least squares, ANOVA and desirability.
//!
//! The pieces of a calibration workflow in the style of Design-Expert, written
//! from the textbook definitions (Montgomery, *Design and Analysis of
//! Experiments*; Myers, Montgomery & Anderson-Cook, *Response Surface
//! Methodology*; Derringer & Suich 1980) so that every number can be checked.
//!
//! - [`design`]: Plackett–Burman, central composite and Box–Behnken designs,
//!   linear coding between coded and natural units;
//! - [`coding`]: consistency check of a level (coding) table;
//! - [`model`]: model terms and the design matrix;
//! - [`fit`]: ordinary least squares;
//! - [`anova`]: analysis of variance, curvature, lack of fit, R² statistics,
//!   model reduction;
//! - [`desirability`]: Derringer–Suich desirability and its optimisation;
//! - [`solve`]: every real solution of two quadratics in two unknowns;
//! - [`data`]: CSV input with file/line/column errors;
//! - [`cli`]: the `xcheck doe` subcommands.

pub mod anova;
pub mod cli;
pub mod coding;
pub mod data;
pub mod design;
pub mod desirability;
pub mod fit;
pub mod model;
pub mod replicates;
pub mod solve;

use std::path::PathBuf;

/// Every error of the DOE module; each names the file, line and column when
/// it comes from an input file.
#[derive(Debug, thiserror::Error)]
pub enum DoeError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A CSV file is malformed.
    #[error("{path}:{line}: malformed CSV: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A required column is missing from a CSV header.
    #[error("{path}:1: missing column `{column}` (header has: {available})")]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The missing column.
        column: String,
        /// The columns that are present.
        available: String,
    },
    /// A cell is not a finite number.
    #[error("{path}:{line}:{col}: column `{column}`: `{value}` is not a finite number")]
    NonNumeric {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// 1-based column number.
        col: usize,
        /// Column name.
        column: String,
        /// The cell text.
        value: String,
    },
    /// A factor named on the command line or in a fit file is unknown.
    #[error("unknown factor `{name}` (known: {known})")]
    UnknownFactor {
        /// The name given.
        name: String,
        /// The names available.
        known: String,
    },
    /// The design matrix does not have full column rank.
    #[error(
        "{context}: singular design: the model has {params} parameters but the design matrix has rank {rank}"
    )]
    SingularDesign {
        /// Where (file, response).
        context: String,
        /// Number of model parameters.
        params: usize,
        /// Numerical rank.
        rank: usize,
    },
    /// Not enough runs for the requested model / statistics.
    #[error("{context}: {message}")]
    NotEnoughRuns {
        /// Where.
        context: String,
        /// What is wrong.
        message: String,
    },
    /// An invalid argument or option value.
    #[error("invalid argument `{arg}`: {message}")]
    BadArgument {
        /// The argument.
        arg: String,
        /// What is wrong.
        message: String,
    },
    /// A JSON fit file could not be parsed or written.
    #[error("{path}:{line}:{col}: {message}")]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 if unknown).
        line: usize,
        /// 1-based column number (0 if unknown).
        col: usize,
        /// What is wrong.
        message: String,
    },
}

impl DoeError {
    /// Process exit code for this error: 2 (bad input) for every variant.
    pub fn exit_code(&self) -> i32 {
        2
    }

    /// Shorthand for [`DoeError::BadArgument`].
    pub fn bad_arg(arg: impl Into<String>, message: impl Into<String>) -> Self {
        DoeError::BadArgument {
            arg: arg.into(),
            message: message.into(),
        }
    }
}
