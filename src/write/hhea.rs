//! `hhea` / `vhea`: the extremes of the metrics and the number of long metrics.
//!
//! Patched in place rather than through write-fonts' typed `Hhea`/`Vhea`: they write the five
//! reserved fields and metricDataFormat as zero and drop bytes after the 36 of the table, while
//! the reader accepts any bytes there.

use super::bytes::{be16, put16};

const ADVANCE_MAX: usize = 10;
const MIN_LEADING_BEARING: usize = 12;
const MIN_TRAILING_BEARING: usize = 14;
const MAX_EXTENT: usize = 16;
const NUMBER_OF_LONG_METRICS: usize = 34;

/// The fields of hhea (or vhea) that new glyphs can change. Horizontal: advanceWidthMax,
/// minLeftSideBearing, minRightSideBearing, xMaxExtent; vertical: advanceHeightMax,
/// minTopSideBearing, minBottomSideBearing, yMaxExtent.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct HeaStats {
    pub(crate) advance_max: u16,
    pub(crate) min_lead: i16,
    pub(crate) min_trail: i16,
    pub(crate) max_extent: i16,
}

impl HeaStats {
    /// The source's values (0 for fields past the end of a short table).
    pub(crate) fn read(hea: &[u8]) -> HeaStats {
        HeaStats {
            advance_max: be16(hea, ADVANCE_MAX).unwrap_or(0),
            min_lead: be16(hea, MIN_LEADING_BEARING).unwrap_or(0) as i16,
            min_trail: be16(hea, MIN_TRAILING_BEARING).unwrap_or(0) as i16,
            max_extent: be16(hea, MAX_EXTENT).unwrap_or(0) as i16,
        }
    }
}

/// Writes `stats` and the number of long metrics (every glyph has one after `hmtx::extend`).
pub(crate) fn apply_stats(hea: &mut [u8], s: &HeaStats, n_metrics: usize) {
    put16(hea, ADVANCE_MAX, s.advance_max);
    put16(hea, MIN_LEADING_BEARING, s.min_lead as u16);
    put16(hea, MIN_TRAILING_BEARING, s.min_trail as u16);
    put16(hea, MAX_EXTENT, s.max_extent as u16);
    put16(hea, NUMBER_OF_LONG_METRICS, n_metrics as u16);
}

#[cfg(test)]
mod tests {
    use super::*;
    use read_fonts::types::{FWord, UfWord};
    use read_fonts::{FontData, FontRead};

    #[test]
    fn offsets_match_read_fonts() {
        let bytes = write_fonts::dump_table(&write_fonts::tables::hhea::Hhea::default()).unwrap();
        let h = read_fonts::tables::hhea::Hhea::read(FontData::new(&bytes)).unwrap();
        assert_eq!(h.advance_width_max_byte_range().start, ADVANCE_MAX);
        assert_eq!(h.min_left_side_bearing_byte_range().start, MIN_LEADING_BEARING);
        assert_eq!(h.min_right_side_bearing_byte_range().start, MIN_TRAILING_BEARING);
        assert_eq!(h.x_max_extent_byte_range().start, MAX_EXTENT);
        assert_eq!(h.number_of_h_metrics_byte_range().start, NUMBER_OF_LONG_METRICS);
        let bytes = write_fonts::dump_table(&write_fonts::tables::vhea::Vhea::default()).unwrap();
        let v = read_fonts::tables::vhea::Vhea::read(FontData::new(&bytes)).unwrap();
        assert_eq!(v.advance_height_max_byte_range().start, ADVANCE_MAX);
        assert_eq!(v.min_top_side_bearing_byte_range().start, MIN_LEADING_BEARING);
        assert_eq!(v.min_bottom_side_bearing_byte_range().start, MIN_TRAILING_BEARING);
        assert_eq!(v.y_max_extent_byte_range().start, MAX_EXTENT);
        assert_eq!(v.number_of_long_ver_metrics_byte_range().start, NUMBER_OF_LONG_METRICS);
    }

    #[test]
    fn apply() {
        let hhea = write_fonts::tables::hhea::Hhea {
            ascender: FWord::new(880),
            advance_width_max: UfWord::new(1000),
            min_left_side_bearing: FWord::new(-20),
            min_right_side_bearing: FWord::new(-5),
            x_max_extent: FWord::new(990),
            number_of_h_metrics: 3,
            ..Default::default()
        };
        let mut bytes = write_fonts::dump_table(&hhea).unwrap();
        bytes[24] = 7; // a reserved field: kept
        let s = HeaStats::read(&bytes);
        assert_eq!(s, HeaStats { advance_max: 1000, min_lead: -20, min_trail: -5, max_extent: 990 });
        apply_stats(&mut bytes, &HeaStats { advance_max: 1024, min_lead: -30, ..s }, 400);
        let h = read_fonts::tables::hhea::Hhea::read(FontData::new(&bytes)).unwrap();
        assert_eq!((h.advance_width_max().to_u16(), h.min_left_side_bearing().to_i16(), h.min_right_side_bearing().to_i16()), (1024, -30, -5));
        assert_eq!((h.x_max_extent().to_i16(), h.number_of_h_metrics(), h.ascender().to_i16()), (990, 400, 880));
        assert_eq!(bytes[24], 7);
        assert_eq!(HeaStats::read(&bytes[..11]).advance_max, 0);
    }
}
