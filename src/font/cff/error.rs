//! Why a CFF table could not be read.

use super::ops::Op;

/// Why a CFF table could not be read. The messages name the part of the table (`CFF charset`,
/// `CFF Top DICT`, ...) and are the ones the tool has always printed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CffReadError {
    #[error("{what}: truncated (need {need} bytes at offset {pos}, table has {len})")]
    Truncated { what: &'static str, need: usize, pos: usize, len: usize },
    #[error("{what}: invalid INDEX offSize {off_size} at offset {start}")]
    IndexOffSize { what: &'static str, off_size: u8, start: usize },
    #[error("{what}: INDEX at offset {start} has first offset {first} (must be 1)")]
    IndexFirstOffset { what: &'static str, start: usize, first: usize },
    #[error("{what}: INDEX at offset {start} extends past the end of the table ({base} + {last} > {len})")]
    IndexPastEnd { what: &'static str, start: usize, base: usize, last: usize, len: usize },
    #[error("{what}: INDEX at offset {start} has decreasing offsets")]
    IndexDecreasing { what: &'static str, start: usize },
    #[error("{what}: truncated DICT")]
    DictTruncated { what: &'static str },
    #[error("{what}: invalid DICT byte {byte} at position {pos}")]
    DictByte { what: &'static str, byte: u8, pos: usize },
    #[error("{what}: more than 48 operands in a DICT entry")]
    DictTooManyOperands { what: &'static str },
    #[error("{what}: DICT ends with operands but no operator")]
    DictTrailingOperands { what: &'static str },
    #[error("{what}: operator {op} needs one integer operand")]
    NotOneInteger { what: &'static str, op: Op },
    #[error("{what}: {op} offset {value} outside the table (length {len})")]
    OffsetOutside { what: &'static str, op: Op, value: i64, len: usize },
    #[error("{what}: Private needs two non-negative integer operands")]
    PrivateOperands { what: &'static str },
    #[error("{what}: Private DICT ({size} bytes at {offset}) outside the table")]
    PrivateOutside { what: &'static str, size: usize, offset: usize },
    #[error("{what}: Subrs offset {offset} outside the table")]
    SubrsOutside { what: &'static str, offset: i64 },
    #[error("{what}: {name} needs one operand")]
    WidthOperand { what: &'static str, name: &'static str },
    #[error("CFF charset: range passes 65535")]
    CharsetRange,
    #[error("CFF charset: unknown format {0}")]
    CharsetFormat(u8),
    #[error("CFF FDSelect: format 3 with no ranges")]
    FdSelectNoRanges,
    #[error("CFF FDSelect: ranges cover {first}..{sentinel}, the font has {num_glyphs} glyphs")]
    FdSelectCoverage { first: usize, sentinel: usize, num_glyphs: usize },
    #[error("CFF FDSelect: ranges not in increasing order")]
    FdSelectOrder,
    #[error("CFF FDSelect: unsupported format {0}")]
    FdSelectFormat(u8),
    #[error("CFF FDSelect: FD {fd} out of range (FDArray has {num_fds})")]
    FdOutOfRange { fd: u8, num_fds: usize },
    #[error("CFF Encoding: unknown format {0}")]
    EncodingFormat(u8),
    #[error("CFF: unsupported major version {0}")]
    Version(u8),
    #[error("CFF: bad header size {0}")]
    HeaderSize(usize),
    #[error("CFF: {0} fonts in the font set (an OpenType CFF table must hold exactly one)")]
    FontSet(usize),
    #[error("CFF: charstring type {0} is not supported")]
    CharstringType(i64),
    #[error("CFF: the Top DICT has no CharStrings")]
    NoCharStrings,
    #[error("CFF: no glyphs (CharStrings INDEX is empty)")]
    NoGlyphs,
    /// A CID-keyed font without one of the parts it needs: "a charset", "FDArray", "FDSelect".
    #[error("CFF: CID-keyed font without {0}")]
    CidWithout(&'static str),
    #[error("CFF: empty FDArray")]
    EmptyFdArray,
    #[error("CFF: the Top DICT has no Private DICT")]
    NoPrivate,
    #[error("CFF: glyph {gid} out of range (the font has {num_glyphs} glyphs)")]
    GlyphOutOfRange { gid: u16, num_glyphs: usize },
}

pub(crate) type Result<T, E = CffReadError> = std::result::Result<T, E>;
