//! Typed errors of the comparison crate.

/// What can go wrong while computing metrics or writing a report.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A file or folder could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error("cannot draw figure {name}: {message}")]
    Plot {
        /// Figure name.
        name: String,
        /// The backend's message.
        message: String,
    },
    /// A CSV table could not be written.
    #[error("cannot write CSV {path}: {message}")]
    Csv {
        /// The path.
        path: String,
        /// The cause.
        message: String,
    },
    /// A sweep's `reference.json` could not be read.
    #[error("cannot read the reference {path}: {message}")]
    Reference {
        /// The path.
        path: String,
        /// The cause.
        message: String,
    },
    /// The summary could not be serialised.
    #[error("cannot serialise the summary: {0}")]
    Json(#[from] serde_json::Error),
}

impl CompareError {
    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        CompareError::Io { path: path.display().to_string(), source }
    }
}
