//! `cmap`: every mapping of the output font, written with write-fonts' typed `Cmap`.

use std::collections::BTreeMap;

use read_fonts::{FontRef, TableProvider};
use skrifa::GlyphId;
use write_fonts::from_obj::ToOwnedTable;
use write_fonts::tables::cmap::{Cmap, Cmap14, CmapSubtable, EncodingRecord, PlatformId};

/// cmap with format 4 + 12 subtables (Unicode and Windows platforms) from `mappings`, plus the
/// source's format 14 (variation sequences) subtable when it has one.
pub(crate) fn build(f: &FontRef<'_>, mappings: &BTreeMap<u32, GlyphId>) -> Result<Vec<u8>, String> {
    let pairs = mappings.iter().filter_map(|(&cp, &g)| Some((char::from_u32(cp)?, g)));
    let mut cmap = Cmap::from_mappings(pairs).map_err(|e| format!("cmap: {e}"))?;
    if let Ok(src) = f.cmap() {
        let uvs = src.encoding_records().iter().find_map(|r| match r.subtable(src.offset_data()) {
            Ok(read_fonts::tables::cmap::CmapSubtable::Format14(t)) => Some(t),
            _ => None,
        });
        if let Some(t) = uvs {
            apply_variation_sequences(&mut cmap, t.to_owned_table());
        }
    }
    write_fonts::dump_table(&cmap).map_err(|e| format!("cmap: {e}"))
}

/// Adds a format 14 subtable (Unicode, encoding 5), encoding records sorted by platform and
/// encoding as the spec requires.
fn apply_variation_sequences(cmap: &mut Cmap, uvs: Cmap14) {
    cmap.encoding_records.push(EncodingRecord::new(PlatformId::Unicode, 5, CmapSubtable::Format14(uvs)));
    cmap.encoding_records.sort_by_key(|r| (r.platform_id as u16, r.encoding_id));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_sorted() {
        let mut cmap = Cmap::from_mappings([('a', GlyphId::new(1)), ('\u{20000}', GlyphId::new(2))]).unwrap();
        apply_variation_sequences(&mut cmap, Cmap14::default());
        let keys: Vec<(u16, u16)> = cmap.encoding_records.iter().map(|r| (r.platform_id as u16, r.encoding_id)).collect();
        let mut sorted = keys.clone();
        sorted.sort();
        assert_eq!(keys, sorted);
        assert!(keys.contains(&(0, 5)));
    }
}
