//! Errors of reading and validating a case.

use thiserror::Error;

/// A case file that cannot be used; every variant names the file.
#[derive(Debug, Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("{path}: cannot read the case file: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// TOML syntax, a missing or unknown field, or a wrong type (the message names it).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message, with the field and line.
        message: String,
    },
    /// A value that parses but is not physical or not usable.
    #[error("{path}: field `{field}`: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// The dotted field name, e.g. `material.poisson_ratio`.
        field: String,
        /// Why it is rejected.
        reason: String,
    },
    /// No file and no bundled case of that name.
    #[error("no case `{0}`: not a file, and not a bundled case (see `ecap-bench cases`)")]
    NotFound(String),
}
