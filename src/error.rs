//! One error enum for the crate. Every variant that concerns a file names it, so that the CLI can
//! print a single line: `error: in.ttf: truncated 'glyf' table`.

use std::path::PathBuf;

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// The file exists but is not a font we can read (bad magic, bad offsets, missing tables...).
    #[error("{path}: {message}")]
    BadFont { path: PathBuf, message: String },
    /// The font is valid but outside what the tool supports (variable fonts, CFF2, ...).
    #[error("{path}: {message}")]
    Unsupported { path: PathBuf, message: String },
    /// A problem in a decomposition (IDS) table.
    #[error("{path}:{line}: {message}")]
    Ids { path: PathBuf, line: usize, message: String },
    /// A problem while building the output font.
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
    /// A problem with a model file or with running the model.
    #[error("{path}: {message}")]
    Model { path: PathBuf, message: String },
    /// A CFF table that could not be read or extended, where no file is named (library use: the
    /// tool itself reports CFF problems as `Write`/`BadFont`, which name the file).
    #[error("{0}")]
    Cff(#[from] crate::write::cff::error::CffError),
    /// Invalid request (bad --chars, unknown block, ...): exit code 2. Only for what the user
    /// asked; faults of files are the variants above, faults of the tool `Internal`.
    #[error("{0}")]
    Usage(String),
    /// A broken invariant inside the tool (a placer that returns the wrong number of placements,
    /// a plan out of order): a bug, reported as an error rather than a panic.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    pub fn bad_font(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Error::BadFont { path: path.into(), message: message.to_string() }
    }
    pub fn unsupported(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Error::Unsupported { path: path.into(), message: message.to_string() }
    }
    pub fn write(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Error::Write { path: path.into(), message: message.to_string() }
    }
    pub fn model(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Error::Model { path: path.into(), message: message.to_string() }
    }
}
