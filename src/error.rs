//! Error types. Every input error names the file, the field path, the line and
//! the allowed range; only `main.rs` turns errors into exit codes.

use std::path::PathBuf;

/// An error in a case or configuration file.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// File.
        file: PathBuf,
        /// OS message.
        message: String,
    },
    /// TOML syntax, unknown key, missing key or wrong type.
    #[error("{file}:{line}: {message}")]
    Syntax {
        /// File.
        file: PathBuf,
        /// 1-based line (0 when unknown).
        line: usize,
        /// Parser message.
        message: String,
    },
    /// A value outside its allowed range, or an inconsistent combination.
    #[error("{file}:{line}: field `{field}`: {message} (allowed: {allowed})")]
    Field {
        /// File.
        file: PathBuf,
        /// 1-based line (0 when unknown).
        line: usize,
        /// Dotted field path, e.g. `law.normal.lambda_p`.
        field: String,
        /// What is wrong.
        message: String,
        /// The allowed range or values.
        allowed: String,
    },
}

/// Any error of the harness, with the exit code class it maps to.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input (exit code 2).
    #[error(transparent)]
    Case(#[from] CaseError),
    /// Output could not be written (exit code 2).
    #[error("{path}: cannot write: {message}")]
    Output {
        /// Path.
        path: PathBuf,
        /// OS message.
        message: String,
    },
    /// An external engine failed (exit code 2).
    #[error("{0}")]
    Engine(String),
    /// A design-of-experiments input error (exit code 2).
    #[error(transparent)]
    Doe(#[from] crate::doe::DoeError),
    /// Any other invalid request (exit code 2).
    #[error("{0}")]
    Invalid(String),
}

/// Result alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;
