//! Reading and parsing TOML input files; errors name the file and the line.

use std::path::Path;

use serde::de::DeserializeOwned;

use super::locate::line_of_offset;
use crate::error::CaseError;

/// Reads a UTF-8 input file.
pub fn read_text(path: &Path) -> Result<String, CaseError> {
    std::fs::read_to_string(path).map_err(|e| CaseError::Io {
        file: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Parses TOML `text`, read from `file`, into `T`: syntax errors, unknown and
/// missing keys and wrong types name the file and the 1-based line (0 when the
/// parser gives no position).
pub fn parse_toml<T: DeserializeOwned>(text: &str, file: &Path) -> Result<T, CaseError> {
    toml::from_str(text).map_err(|e| CaseError::Syntax {
        file: file.to_path_buf(),
        line: e.span().map(|s| line_of_offset(text, s.start)).unwrap_or(0),
        message: e.message().trim().to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct T {
        a: f64,
    }

    #[test]
    fn a_syntax_error_names_the_file_and_its_line() {
        let e = parse_toml::<T>("a = 1.0\nb = 2.0\n", Path::new("x.toml")).unwrap_err();
        let CaseError::Syntax {
            file,
            line,
            message,
        } = e
        else {
            panic!("not a syntax error: {e}");
        };
        assert_eq!(file, Path::new("x.toml"));
        assert_eq!(line, 2);
        assert!(message.contains("unknown field `b`"), "{message}");
    }

    #[test]
    fn a_missing_file_is_an_io_error_naming_it() {
        let e = read_text(Path::new("/nonexistent/case.toml")).unwrap_err();
        assert!(matches!(e, CaseError::Io { .. }));
        assert!(
            e.to_string()
                .starts_with("/nonexistent/case.toml: cannot read"),
            "{e}"
        );
    }
}
