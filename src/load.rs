//! Reading law specifications from RON files, with errors that point into the file.

use std::path::Path;

use crate::contact::{ContactError, LawSpec};

/// Why a law file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The text is not a valid specification (syntax, unknown or missing field, wrong type).
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What ron reported, naming the field where it can.
        message: String,
    },
    /// The specification parsed but a value is out of its range, or the combination is not offered.
    #[error("{file}: law: {source}")]
    Invalid {
        /// The file.
        file: String,
        /// The parameter and its valid range.
        source: ContactError,
    },
}

/// Parses and validates a law specification; `file` names the source in messages.
pub fn law_from_str(text: &str, file: &str) -> Result<LawSpec, LoadError> {
    let spec: LawSpec = entrain_base::ron::parse(text).map_err(|e| LoadError::Syntax {
        file: file.to_owned(),
        line: e.line,
        column: e.column,
        message: e.message,
    })?;
    spec.validate().map_err(|source| LoadError::Invalid {
        file: file.to_owned(),
        source,
    })?;
    Ok(spec)
}

/// Reads, parses and validates a law specification file.
pub fn law_from_file(path: impl AsRef<Path>) -> Result<LawSpec, LoadError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
        file: file.clone(),
        source,
    })?;
    law_from_str(&text, &file)
}
