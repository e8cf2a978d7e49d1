//! Why a CFF table could not be extended: its own file, so that the crate's error type can carry
//! it without depending on the writer (which takes composed outlines: `crate::compose`), and the
//! modules keep one direction (ids → plan → place → compose → write).

use super::charstring::CharstringError;
use crate::font::cff::CffReadError;

/// Why a CFF table could not be extended. The messages are one line, prefixed with `CFF` like
/// the reader's.
#[derive(Debug, thiserror::Error)]
pub enum CffError {
    /// The source table could not be read.
    #[error(transparent)]
    Read(#[from] CffReadError),
    #[error("CFF: {old} + {new} glyphs is more than the 65535 a font can hold")]
    TooManyGlyphs { old: usize, new: usize },
    #[error("CFF: new glyph {index} ({name}): FD {fd} out of range (FDArray has {num_fds})")]
    NewGlyphFd { index: usize, name: String, fd: u16, num_fds: usize },
    #[error("CFF: new glyph {index} ({name}): {source}")]
    NewGlyphOutline { index: usize, name: String, source: CharstringError },
    #[error("CFF: cannot extend predefined charset {charset} with {num_glyphs} glyphs")]
    PredefinedCharset { charset: usize, num_glyphs: usize },
    #[error("CFF: no free CID left")]
    NoFreeCid,
    #[error("CFF: invalid glyph name {0:?}")]
    InvalidName(String),
    #[error("CFF: glyph name {0:?} is already used")]
    DuplicateName(String),
    #[error("CFF: invalid PostScript name {0:?} (1-63 printable ASCII characters, none of [](){{}}<>/%)")]
    InvalidFontName(String),
    #[error("CFF: String INDEX full")]
    StringIndexFull,
    #[error("CFF: INDEX of {0} items (at most 65535)")]
    IndexTooManyItems(usize),
    #[error("CFF: INDEX data too large")]
    IndexDataTooLarge,
    #[error("CFF: table of {0} bytes is too large")]
    TableTooLarge(usize),
    #[error("CFF: internal layout error (missing target)")]
    LayoutMissingTarget,
    #[error("CFF: internal layout error ({written} bytes written, {planned} planned)")]
    LayoutSize { written: usize, planned: usize },
}
