//! Writing `CFF ` (version 1) tables: the source table with new glyphs appended.
//!
//! write-fonts cannot write CFF, so the table is parsed (`font::cff`, shared with the reader that
//! validates the source) and laid out again here: Header, Name INDEX, Top DICT INDEX, String
//! INDEX, Global Subr INDEX, then Encoding (custom only), charset, FDSelect, CharStrings, FDArray,
//! and every Private DICT followed by its local Subrs. Existing charstrings, subroutines and DICT
//! operands are copied as bytes; only offsets are re-encoded, always in the 5-byte integer form so
//! that the layout is computed in one pass. New glyphs become plain Type 2 charstrings
//! (rmoveto/rlineto/rrcurveto/endchar, no hints, no subroutines).
//!
//! - `layout`: the steps of writing a table (new glyphs, charset, Top DICT, offsets, bytes);
//! - `index`, `dict`, `charset`: encoding INDEXes, DICT operands, charset and FDSelect;
//! - `charstring`: the Type 2 charstring encoder for new outlines.
//!
//! Both name-keyed and CID-keyed fonts are handled. Everything is `bytes → bytes`; malformed
//! input gives `Err(CffError)`, never a panic. CFF2 is not handled (the caller refuses it).

mod charset;
mod charstring;
mod dict;
pub(crate) mod error;
mod index;
mod layout;

use kurbo::BezPath;

use crate::font::cff::{Cff, Charset};

pub use charstring::CharstringError;
pub use error::CffError;

/// A new glyph's outline: a path, or a composed glyph's stored outline, made a path only while
/// its charstring is encoded (a completion's outlines are not all paths at once).
#[derive(Clone, Copy, Debug)]
pub enum CffOutline<'a> {
    Path(&'a BezPath),
    Stored(&'a crate::compose::Outline),
}

impl<'a> From<&'a BezPath> for CffOutline<'a> {
    fn from(p: &'a BezPath) -> Self {
        CffOutline::Path(p)
    }
}

impl CffOutline<'_> {
    /// The outline as a path.
    pub fn path(&self) -> std::borrow::Cow<'_, BezPath> {
        match *self {
            CffOutline::Path(p) => std::borrow::Cow::Borrowed(p),
            CffOutline::Stored(o) => std::borrow::Cow::Owned(o.to_path()),
        }
    }
}

/// A glyph to append to a CFF font.
#[derive(Clone, Copy, Debug)]
pub struct NewCffGlyph<'a> {
    /// Glyph name; used by name-keyed fonts (charset SID, added to the String INDEX if needed),
    /// ignored by CID-keyed fonts.
    pub name: &'a str,
    /// Outline in font units (y up). Quadratic segments are converted exactly to cubics.
    pub outline: CffOutline<'a>,
    /// Advance width, encoded relative to the Private DICT's nominalWidthX (omitted when it
    /// equals defaultWidthX).
    pub advance: u16,
    /// CID-keyed fonts: FD index of the new glyph; `None` uses the FD of glyph 0. Ignored by
    /// name-keyed fonts.
    pub fd: Option<u16>,
}

/// Returns a new CFF table: `cff` with `new` appended, in order, as glyphs `num_glyphs..`.
///
/// CID-keyed fonts: the new glyphs get CIDs `max CID + 1, + 2, …` (or, if that passes 65535, the
/// lowest unused CIDs), FDSelect is extended and CIDCount raised to cover them. Name-keyed fonts:
/// the charset gets the glyphs' names (new strings appended to the String INDEX); the Encoding
/// is kept as is.
pub fn extend_cff(cff: &[u8], new: &[NewCffGlyph]) -> Result<Vec<u8>, CffError> {
    extend(cff, new, None)
}

/// A companion font's table (`--split-output`): `notdef` (the source's glyph 0, drawn from its
/// outline) and `new`, without the source's subroutines. Nothing left calls them (new glyphs
/// never do, and glyph 0 is encoded again from its outline), and they are most of a large
/// font's table: Noto Serif CJK SC's companion for three characters was 1.26 MB, all of it
/// subroutines of glyphs it does not have. Private DICTs and FDs are kept (their hint values
/// and FontNames), without their Subrs.
pub fn companion(cff: &[u8], notdef: &NewCffGlyph, new: &[NewCffGlyph], names: Option<&CffNames>) -> Result<Vec<u8>, CffError> {
    let mut font = Cff::parse(cff)?;
    keep_first_glyphs(&mut font, 1);
    // Glyph 0 keeps its FD (CID-keyed) or the Top DICT's Private (name-keyed), as a new glyph
    // would: encoded with that Private's widths.
    let fd = font.fd_select.as_ref().and_then(|s| s.first()).map(|&fd| fd as u16);
    let glyph0 = layout::encode_glyph(&font, fd, notdef, 0)?;
    font.charstrings = vec![&glyph0];
    font.global_subrs = &[0, 0]; // an empty INDEX
    for p in &mut font.privates {
        p.subrs = None;
        p.entries.retain(|e| e.op != crate::font::cff::OP_SUBRS);
    }
    layout::write(&font, new, names)
}

/// New names for a CFF table (a renamed font, or the companion font), taken from the `name`
/// table the writer writes so that both say the same.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CffNames {
    /// The PostScript name: the Name INDEX's entry (name ID 6).
    pub font_name: String,
    /// The Top DICT's FullName (name ID 4), replaced where the source has one.
    pub full_name: String,
    /// The Top DICT's FamilyName (name ID 1), replaced where the source has one.
    pub family_name: String,
}

/// The general form of [`extend_cff`]: appends `new`, and with `names` renames the font: the
/// Name INDEX, the Top DICT's FullName and FamilyName, and every Font DICT FontName that starts
/// with the old PostScript name or its family part (CID-keyed fonts name their FDs
/// "NotoSansCJKsc-Regular-Alphabetic" and so on: the prefix is replaced, the rest kept). A
/// companion font's table, which keeps only glyph 0, is [`companion`]'s.
pub fn extend(cff: &[u8], new: &[NewCffGlyph], names: Option<&CffNames>) -> Result<Vec<u8>, CffError> {
    layout::write(&Cff::parse(cff)?, new, names)
}

/// Drops every glyph of `font` past the first `keep` (at least .notdef): its charstring, charset
/// entry and FDSelect entry ([`companion`] keeps glyph 0).
fn keep_first_glyphs(font: &mut Cff, keep: usize) {
    let keep = keep.max(1).min(font.charstrings.len());
    font.charstrings.truncate(keep);
    if let Charset::Ids(ids) = &mut font.charset {
        ids.truncate(keep);
    }
    if let Some(sel) = &mut font.fd_select {
        sel.truncate(keep);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::font::cff::fd_of_glyph;

    fn fixture_cffs() -> Vec<Vec<u8>> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fonts-fixtures");
        ["NotoSansSC-subset.otf", "NotoSansSC-namekeyed-subset.otf"]
            .iter()
            .map(|name| {
                let data = std::fs::read(dir.join(name)).unwrap();
                let font = read_fonts::FontRef::new(&data).unwrap();
                font.table_data(read_fonts::types::Tag::new(b"CFF ")).unwrap().as_bytes().to_vec()
            })
            .collect()
    }

    /// Truncated and corrupted tables give errors (or some table), never a panic.
    #[test]
    fn malformed_tables_do_not_panic() {
        let mut p = BezPath::new();
        p.move_to((0.0, 0.0));
        p.line_to((100.0, 0.0));
        let new = [NewCffGlyph { name: "n.e.w", outline: (&p).into(), advance: 500, fd: Some(0) }];
        for cff in fixture_cffs() {
            assert!(extend_cff(&cff, &new).is_ok());
            // Every truncation inside the header/DICT/charset area, then a sample of the rest.
            let mut lens: Vec<usize> = (0..cff.len().min(4000)).collect();
            lens.extend((4000..cff.len()).step_by(97));
            for len in lens {
                let _ = extend_cff(&cff[..len], &new);
                let _ = fd_of_glyph(&cff[..len], 1);
            }
            let mut seed = 0x2545_f491_4f6c_dd1du64;
            let mut rand = move || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                seed
            };
            let iters = std::env::var("CFF_FUZZ_ITERS").ok().and_then(|v| v.parse().ok()).unwrap_or(3000);
            for _ in 0..iters {
                let mut bad = cff.clone();
                for _ in 0..1 + rand() % 4 {
                    // Mostly the structural start of the table, where offsets and counts live.
                    let span = if rand() % 4 == 0 { bad.len() } else { bad.len().min(1500) };
                    let at = (rand() as usize) % span;
                    bad[at] = rand() as u8;
                }
                let _ = extend_cff(&bad, &new);
                let _ = extend_cff(&bad, &[]);
            }
        }
    }

    #[test]
    fn messages() {
        let cff = &fixture_cffs()[0];
        let p = BezPath::new();
        let err = extend_cff(cff, &[NewCffGlyph { name: "x", outline: (&p).into(), advance: 0, fd: Some(200) }]).unwrap_err();
        assert!(err.to_string().starts_with("CFF: new glyph 0 (x): FD 200 out of range (FDArray has "), "{err}");
        let err = extend_cff(&cff[..2], &[]).unwrap_err();
        assert_eq!(err.to_string(), "CFF header: truncated (need 1 bytes at offset 2, table has 2)");
    }
}
