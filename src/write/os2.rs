//! `OS/2`: the Unicode ranges and the first/last character of the new cmap, and the average
//! advance width of the new glyph set.
//!
//! Patched in place rather than through write-fonts' typed `Os2`: write-fonts derives the
//! version from the fields present (a version 2 or 3 table would be written as version 4), and
//! the version 0 tables the reader accepts come in several lengths (68 or 78 bytes).

use std::collections::BTreeMap;

use skrifa::GlyphId;

use super::bytes::put16;

/// ulUnicodeRange2: bits 32..63.
const UNICODE_RANGE_2: usize = 46;
const FIRST_CHAR_INDEX: usize = 64;
const LAST_CHAR_INDEX: usize = 66;
const VERSION: usize = 0;
const X_AVG_CHAR_WIDTH: usize = 2;
/// Every version holds the fields above.
const MIN_LEN: usize = 68;

/// xAvgCharWidth: from version 3 on, the average advance of all glyphs with a non-zero advance
/// (rounded half to even, as font review tools compute it: a new CJK glyph set moves it, Smiley
/// Sans's from 769 to 796). Versions 0–2 weight the Latin lowercase letters, which new glyphs do
/// not change, so they are kept.
pub(crate) fn apply_avg_char_width(os2: &mut [u8], average: Option<u16>) {
    let version = u16::from_be_bytes([os2[VERSION], os2[VERSION + 1]]);
    if let (true, Some(avg)) = (version >= 3, average) {
        put16(os2, X_AVG_CHAR_WIDTH, avg);
    }
}

/// The average of the non-zero advances of an `hmtx` table of long metrics only (as
/// `hmtx::extend` writes it).
pub(crate) fn average_advance(hmtx: &[u8]) -> Option<u16> {
    let advances = hmtx.chunks_exact(4).map(|m| u16::from_be_bytes([m[0], m[1]]) as u64).filter(|&a| a > 0);
    let (sum, n) = advances.fold((0u64, 0u64), |(s, n), a| (s + a, n + 1));
    (n > 0).then(|| (sum as f64 / n as f64).round_ties_even().min(u16::MAX as f64) as u16)
}

/// Bit 59 (CJK Unified Ideographs), and bit 57 (non-plane 0) when a new character needs it.
pub(crate) fn apply_unicode_ranges(os2: &mut [u8], new_cps: &[u32]) {
    let r = &os2[UNICODE_RANGE_2..UNICODE_RANGE_2 + 4];
    let r2 = u32::from_be_bytes([r[0], r[1], r[2], r[3]]);
    let mut bits = r2 | (1 << (59 - 32)); // bit 59: CJK Unified Ideographs
    if new_cps.iter().any(|&c| c > 0xFFFF) {
        bits |= 1 << (57 - 32); // bit 57: non-plane 0
    }
    os2[UNICODE_RANGE_2..UNICODE_RANGE_2 + 4].copy_from_slice(&bits.to_be_bytes());
}

/// usFirstCharIndex / usLastCharIndex of `mappings` (capped at 0xFFFF).
pub(crate) fn apply_char_indices(os2: &mut [u8], mappings: &BTreeMap<u32, GlyphId>) {
    let first = mappings.keys().next().copied().unwrap_or(0).min(0xFFFF) as u16;
    let last = mappings.keys().next_back().copied().unwrap_or(0).min(0xFFFF) as u16;
    put16(os2, FIRST_CHAR_INDEX, first);
    put16(os2, LAST_CHAR_INDEX, last);
}

/// The source's table with the new characters accounted for; unchanged when there are none or
/// the table is too short to hold the fields.
pub(crate) fn extend(source: &[u8], new_cps: &[u32], mappings: &BTreeMap<u32, GlyphId>, average_advance: Option<u16>) -> Vec<u8> {
    let mut os2 = source.to_vec();
    if os2.len() >= MIN_LEN && !new_cps.is_empty() {
        apply_unicode_ranges(&mut os2, new_cps);
        apply_char_indices(&mut os2, mappings);
        apply_avg_char_width(&mut os2, average_advance);
    }
    os2
}

/// PANOSE byte offsets in OS/2: bFamilyType and bProportion.
const PANOSE_FAMILY: usize = 32;
const PANOSE_PROPORTION: usize = 35;

/// Marks the font monospaced in PANOSE (bProportion 9), where its family kind is Latin Text (2,
/// the kind CJK fonts give; the proportion digit means something else for other kinds). For a
/// companion font, whose glyphs are full-width ideographs and two blanks: monospaced in fact, as
/// fontbakery's opentype/monospace judges a font of at most two advance widths.
pub(crate) fn apply_monospaced_panose(os2: &mut [u8]) {
    if os2.len() > PANOSE_PROPORTION && os2[PANOSE_FAMILY] == 2 {
        os2[PANOSE_PROPORTION] = 9;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use read_fonts::{FontData, FontRead};

    fn v4() -> Vec<u8> {
        let os2 = write_fonts::tables::os2::Os2 {
            ul_unicode_range_1: 1,
            ul_unicode_range_2: 1 << 3,
            us_first_char_index: 0x20,
            us_last_char_index: 0x7e,
            sx_height: Some(500),
            s_cap_height: Some(700),
            us_default_char: Some(0),
            us_break_char: Some(32),
            us_max_context: Some(2),
            ul_code_page_range_1: Some(1),
            ul_code_page_range_2: Some(0),
            ..Default::default()
        };
        write_fonts::dump_table(&os2).unwrap()
    }

    #[test]
    fn offsets_match_read_fonts() {
        let bytes = v4();
        let t = read_fonts::tables::os2::Os2::read(FontData::new(&bytes)).unwrap();
        assert_eq!(t.ul_unicode_range_2_byte_range().start, UNICODE_RANGE_2);
        assert_eq!(t.us_first_char_index_byte_range().start, FIRST_CHAR_INDEX);
        assert_eq!(t.us_last_char_index_byte_range().start, LAST_CHAR_INDEX);
    }

    #[test]
    fn apply() {
        let source = v4();
        let mappings: BTreeMap<u32, GlyphId> = [(0x20, GlyphId::new(1)), (0x4E00, GlyphId::new(2)), (0x20000, GlyphId::new(3))].into();
        assert_eq!(extend(&source, &[], &mappings, Some(1)), source);
        assert_eq!(extend(&source[..60], &[0x4E00], &mappings, Some(1)), source[..60]);
        let out = extend(&source, &[0x4E00, 0x20000], &mappings, None);
        let t = read_fonts::tables::os2::Os2::read(FontData::new(&out)).unwrap();
        assert_eq!(t.ul_unicode_range_2(), (1 << 3) | (1 << 27) | (1 << 25));
        assert_eq!((t.us_first_char_index(), t.us_last_char_index()), (0x20, 0xFFFF));
        assert_eq!(t.ul_unicode_range_1(), 1);
        assert_eq!(t.version(), 4);
        let bmp_only = extend(&source, &[0x4E00], &mappings, None);
        let t = read_fonts::tables::os2::Os2::read(FontData::new(&bmp_only)).unwrap();
        assert_eq!(t.ul_unicode_range_2(), (1 << 3) | (1 << 27));
        // xAvgCharWidth: set on version 3 and later, kept before.
        let avg = |bytes: &[u8]| read_fonts::tables::os2::Os2::read(FontData::new(bytes)).unwrap().x_avg_char_width();
        assert_eq!(avg(&extend(&source, &[0x4E00], &mappings, Some(796))), 796);
        let mut v2 = source.clone();
        v2[1] = 2;
        assert_eq!(avg(&extend(&v2, &[0x4E00], &mappings, Some(796))), avg(&source));
    }

    #[test]
    fn average_of_non_zero_advances() {
        let hmtx: Vec<u8> = [(0u16, 0i16), (500, 1), (1000, 2), (0, 3), (501, 0)].iter().flat_map(|(a, b)| [a.to_be_bytes(), b.to_be_bytes()].concat()).collect();
        assert_eq!(average_advance(&hmtx), Some(667));
        // Ties go to the even value, as Python's round() does.
        let hmtx: Vec<u8> = [(1u16, 0i16), (2, 0)].iter().flat_map(|(a, b)| [a.to_be_bytes(), b.to_be_bytes()].concat()).collect();
        assert_eq!(average_advance(&hmtx), Some(2));
        assert_eq!(average_advance(&[0, 0, 0, 0]), None);
    }
}
