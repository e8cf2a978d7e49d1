//! `maxp`: the glyph count and, for TrueType, the version 1.0 maxima of the new glyf table.
//!
//! Patched in place rather than through write-fonts' typed `Maxp`: the reader accepts CFF fonts
//! with a version 1.0 `maxp` of any length (a typed round trip needs all 32 bytes and would
//! rewrite a short one), and bytes after the last field would be dropped.

use super::bytes::put16;
use super::truetype::GlyfOutput;

const NUM_GLYPHS: usize = 4;
const MAX_POINTS: usize = 6;
const MAX_CONTOURS: usize = 8;
const MAX_COMPOSITE_POINTS: usize = 10;
const MAX_COMPOSITE_CONTOURS: usize = 12;
const MAX_COMPONENT_ELEMENTS: usize = 28;
const MAX_COMPONENT_DEPTH: usize = 30;
/// Length of a version 1.0 table.
const LEN_1_0: usize = 32;

pub(crate) fn apply_num_glyphs(maxp: &mut [u8], num_glyphs: u16) {
    put16(maxp, NUM_GLYPHS, num_glyphs);
}

/// The outline maxima of a TrueType font (version 1.0 fields; left alone in a shorter table).
/// The hinting fields (zones, storage, functions, stack, instructions) are the source's: the new
/// glyphs have no instructions.
pub(crate) fn apply_glyf_maxima(maxp: &mut [u8], glyf: &GlyfOutput) {
    if maxp.len() >= LEN_1_0 {
        put16(maxp, MAX_POINTS, glyf.max_points);
        put16(maxp, MAX_CONTOURS, glyf.max_contours);
        put16(maxp, MAX_COMPOSITE_POINTS, glyf.max_composite_points);
        put16(maxp, MAX_COMPOSITE_CONTOURS, glyf.max_composite_contours);
        put16(maxp, MAX_COMPONENT_ELEMENTS, glyf.max_component_elements);
        put16(maxp, MAX_COMPONENT_DEPTH, glyf.max_component_depth);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use read_fonts::{FontData, FontRead};

    fn v1() -> Vec<u8> {
        let maxp = write_fonts::tables::maxp::Maxp {
            num_glyphs: 10,
            max_points: Some(1),
            max_contours: Some(2),
            max_composite_points: Some(3),
            max_composite_contours: Some(4),
            max_zones: Some(2),
            max_twilight_points: Some(6),
            max_storage: Some(7),
            max_function_defs: Some(8),
            max_instruction_defs: Some(9),
            max_stack_elements: Some(10),
            max_size_of_instructions: Some(11),
            max_component_elements: Some(12),
            max_component_depth: Some(13),
        };
        write_fonts::dump_table(&maxp).unwrap()
    }

    #[test]
    fn apply() {
        let mut bytes = v1();
        assert_eq!(bytes.len(), LEN_1_0);
        apply_num_glyphs(&mut bytes, 300);
        let glyf = GlyfOutput {
            max_points: 101,
            max_contours: 102,
            max_composite_points: 103,
            max_composite_contours: 104,
            max_component_elements: 105,
            max_component_depth: 106,
            ..Default::default()
        };
        apply_glyf_maxima(&mut bytes, &glyf);
        let m = read_fonts::tables::maxp::Maxp::read(FontData::new(&bytes)).unwrap();
        assert_eq!(m.num_glyphs(), 300);
        assert_eq!((m.max_points(), m.max_contours()), (Some(101), Some(102)));
        assert_eq!((m.max_composite_points(), m.max_composite_contours()), (Some(103), Some(104)));
        assert_eq!((m.max_zones(), m.max_size_of_instructions()), (Some(2), Some(11)));
        assert_eq!((m.max_component_elements(), m.max_component_depth()), (Some(105), Some(106)));

        // Version 0.5 (CFF): the count only; a short table is not extended.
        let mut v05 = write_fonts::dump_table(&write_fonts::tables::maxp::Maxp { num_glyphs: 5, ..Default::default() }).unwrap();
        apply_num_glyphs(&mut v05, 7);
        apply_glyf_maxima(&mut v05, &glyf);
        assert_eq!(v05, [0, 0, 0x50, 0, 0, 7]);
    }
}
