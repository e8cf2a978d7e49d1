//! `head`: long loca offsets for TrueType, the bounding box grown over the new glyphs, and an
//! optional modification time.
//!
//! Patched in place rather than through write-fonts' typed `Head`, because a typed round trip
//! changes bytes of valid fonts: read-fonts reads `flags` and `macStyle` with
//! `from_bits_truncate` (reserved bits set by some fonts would be cleared), write-fonts writes
//! the version as 1.0 (the reader accepts any 1.x) and drops bytes after the 54 of the table.

use kurbo::Rect;

use super::bytes::{be16, put16};

const MODIFIED: usize = 28;
const X_MIN: usize = 36;
const Y_MIN: usize = 38;
const X_MAX: usize = 40;
const Y_MAX: usize = 42;
const INDEX_TO_LOC_FORMAT: usize = 50;
/// Length of a version 1.0 table.
const LEN: usize = 54;

/// The source's table, checked to hold every field.
pub(crate) fn source(raw: &[u8]) -> Result<Vec<u8>, String> {
    if raw.len() < LEN {
        return Err("'head' table too short".into());
    }
    Ok(raw.to_vec())
}

/// indexToLocFormat 1: the TrueType writer always writes long loca offsets.
pub(crate) fn apply_long_loca(head: &mut [u8]) {
    put16(head, INDEX_TO_LOC_FORMAT, 1);
}

/// Grows the bounding box to cover `bboxes` (already rounded outwards).
pub(crate) fn apply_bbox(head: &mut [u8], bboxes: &[Rect]) {
    let all = bboxes.iter().fold(None::<Rect>, |acc, b| Some(acc.map_or(*b, |a| a.union(*b))));
    if let Some(b) = all {
        let get = |o| be16(head, o).unwrap_or(0) as i16;
        let (x0, y0, x1, y1) = (get(X_MIN).min(b.x0 as i16), get(Y_MIN).min(b.y0 as i16), get(X_MAX).max(b.x1 as i16), get(Y_MAX).max(b.y1 as i16));
        for (o, v) in [(X_MIN, x0), (Y_MIN, y0), (X_MAX, x1), (Y_MAX, y1)] {
            put16(head, o, v as u16);
        }
    }
}

/// head.modified from seconds since 1970 (head counts from 1904).
pub(crate) fn apply_modified(head: &mut [u8], unix_secs: u64) {
    let mac = unix_secs.saturating_add(2_082_844_800);
    head[MODIFIED..MODIFIED + 8].copy_from_slice(&mac.to_be_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;
    use read_fonts::{FontData, FontRead};

    fn sample() -> Vec<u8> {
        let head = write_fonts::tables::head::Head {
            units_per_em: 1000,
            x_min: -10,
            y_min: -120,
            x_max: 900,
            y_max: 880,
            ..Default::default()
        };
        let mut bytes = write_fonts::dump_table(&head).unwrap();
        bytes[16] = 0x80; // a reserved flags bit (15): kept
        bytes
    }

    #[test]
    fn offsets_match_read_fonts() {
        let bytes = sample();
        let h = read_fonts::tables::head::Head::read(FontData::new(&bytes)).unwrap();
        assert_eq!(h.modified_byte_range().start, MODIFIED);
        assert_eq!(h.x_min_byte_range().start, X_MIN);
        assert_eq!(h.y_min_byte_range().start, Y_MIN);
        assert_eq!(h.x_max_byte_range().start, X_MAX);
        assert_eq!(h.y_max_byte_range().start, Y_MAX);
        assert_eq!(h.index_to_loc_format_byte_range().start, INDEX_TO_LOC_FORMAT);
        assert_eq!(bytes.len(), LEN);
    }

    #[test]
    fn apply() {
        let mut bytes = source(&sample()).unwrap();
        apply_long_loca(&mut bytes);
        apply_bbox(&mut bytes, &[Rect::new(0.0, -200.0, 950.0, 800.0), Rect::new(-5.0, 0.0, 10.0, 890.0)]);
        apply_bbox(&mut bytes, &[]);
        apply_modified(&mut bytes, 1_700_000_000);
        let h = read_fonts::tables::head::Head::read(FontData::new(&bytes)).unwrap();
        assert_eq!(h.index_to_loc_format(), 1);
        assert_eq!((h.x_min(), h.y_min(), h.x_max(), h.y_max()), (-10, -200, 950, 890));
        assert_eq!(h.modified().as_secs(), 1_700_000_000 + 2_082_844_800);
        assert_eq!(bytes[..MODIFIED], sample()[..MODIFIED]);
        assert_eq!(bytes[16], 0x80);
        assert!(source(&bytes[..53]).is_err());
    }
}
