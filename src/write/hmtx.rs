//! `hmtx` / `vmtx`: one long metric per glyph, the source's values kept and the new glyphs'
//! appended; and the hhea/vhea figures that follow from them.
//!
//! Written with write-fonts' typed tables: the table is built from scratch (every glyph gets a
//! long metric, no trailing bearing array), so the typed table gives exactly these bytes.

use read_fonts::{FontRef, TableProvider, types::Tag};
use write_fonts::tables::hmtx::{Hmtx, LongMetric};
use write_fonts::tables::vmtx::Vmtx;

use super::hhea::HeaStats;

/// Rebuilds hmtx (or vmtx) with one long metric per glyph: original values kept, new rows
/// `(advance, leading bearing, trailing extent)` appended, where the extent is xMax (or, for
/// vertical, the distance from the origin to yMin) used for the trailing bearing; `None` for a
/// glyph without ink (a space), which, as in fontTools, does not count in the bearing figures.
///
/// `kept_extents`: for a font that keeps only some of the source's glyphs (the companion font),
/// the trailing extent of each kept glyph; the hhea/vhea figures are then those of the kept and
/// new glyphs alone, not the source's (its widest glyph is gone).
pub(crate) fn extend(
    f: &FontRef<'_>,
    vertical: bool,
    n_old: usize,
    new: impl Iterator<Item = (u16, i16, Option<i16>)>,
    kept_extents: Option<&[i16]>,
) -> Result<(Vec<u8>, HeaStats), String> {
    let (long, short): (Vec<(u16, i16)>, Vec<i16>) = if vertical {
        let t = f.vmtx().map_err(|e| format!("bad 'vmtx' table: {e}"))?;
        (t.v_metrics().iter().map(|m| (m.advance(), m.side_bearing())).collect(), t.top_side_bearings().iter().map(|v| v.get()).collect())
    } else {
        let t = f.hmtx().map_err(|e| format!("bad 'hmtx' table: {e}"))?;
        (t.h_metrics().iter().map(|m| (m.advance(), m.side_bearing())).collect(), t.left_side_bearings().iter().map(|v| v.get()).collect())
    };
    if long.is_empty() {
        return Err(format!("'{}' has no long metrics", if vertical { "vmtx" } else { "hmtx" }));
    }
    let hea = if vertical { f.table_data(Tag::new(b"vhea")) } else { f.table_data(Tag::new(b"hhea")) };
    let mut stats = HeaStats::read(hea.map_or(&[][..], |d| d.as_bytes()));
    if let Some(extents) = kept_extents {
        stats = HeaStats { advance_max: 0, min_lead: i16::MAX, min_trail: i16::MAX, max_extent: i16::MIN };
        let kept = extend_rows(&long, &short, n_old, std::iter::empty(), &mut stats);
        for (m, &extent) in kept.iter().zip(extents) {
            grow(&mut stats, m.advance, m.side_bearing, Some(extent));
        }
    }
    let metrics = extend_rows(&long, &short, n_old, new, &mut stats);
    let bytes = if vertical { write_fonts::dump_table(&Vmtx::new(metrics, Vec::new())) } else { write_fonts::dump_table(&Hmtx::new(metrics, Vec::new())) };
    let bytes = bytes.map_err(|e| format!("'{}': {e}", if vertical { "vmtx" } else { "hmtx" }))?;
    Ok((bytes, stats))
}

/// Long metrics of the `n_old` kept glyphs (a glyph past the long metrics has the last advance
/// and its own bearing) followed by the new rows, with `stats` grown over the new rows.
fn extend_rows(
    long: &[(u16, i16)],
    short: &[i16],
    n_old: usize,
    new: impl Iterator<Item = (u16, i16, Option<i16>)>,
    stats: &mut HeaStats,
) -> Vec<LongMetric> {
    let mut out = Vec::with_capacity(n_old + 64);
    let last_adv = long.last().map(|m| m.0).unwrap_or(0);
    for i in 0..n_old {
        let (a, b) = match long.get(i) {
            Some(m) => *m,
            None => (last_adv, short.get(i - long.len()).copied().unwrap_or(0)),
        };
        out.push(LongMetric::new(a, b));
    }
    for (a, lead, extent) in new {
        out.push(LongMetric::new(a, lead));
        grow(stats, a, lead, extent);
    }
    out
}

/// `stats` grown over one glyph's row.
fn grow(stats: &mut HeaStats, advance: u16, lead: i16, extent: Option<i16>) {
    stats.advance_max = stats.advance_max.max(advance);
    let Some(extent) = extent else { return };
    stats.min_lead = stats.min_lead.min(lead);
    // Horizontal: the extent is xMax, right bearing = advance - xMax. Vertical: the extent is
    // the distance from the origin to yMin, bottom bearing = advance - it.
    stats.min_trail = stats.min_trail.min((advance as i32 - extent as i32).clamp(-32768, 32767) as i16);
    stats.max_extent = stats.max_extent.max(extent);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_and_stats() {
        let mut stats = HeaStats { advance_max: 1000, min_lead: 0, min_trail: 10, max_extent: 900 };
        let rows = extend_rows(&[(500, 1), (600, 2)], &[3, 4], 4, [(1100, -5, Some(1200)), (1000, 20, Some(950)), (1200, 0, None)].into_iter(), &mut stats);
        let got: Vec<(u16, i16)> = rows.iter().map(|m| (m.advance, m.side_bearing)).collect();
        assert_eq!(got, [(500, 1), (600, 2), (600, 3), (600, 4), (1100, -5), (1000, 20), (1200, 0)]);
        // The blank glyph counts in the widest advance only.
        assert_eq!(stats, HeaStats { advance_max: 1200, min_lead: -5, min_trail: -100, max_extent: 1200 });
        // Kept glyphs only (a companion font keeps glyph 0).
        let rows = extend_rows(&[(500, 1), (600, 2)], &[], 1, std::iter::empty(), &mut stats);
        assert_eq!(rows.len(), 1);
    }

    #[test]
    fn typed_bytes_are_plain_pairs() {
        let bytes = write_fonts::dump_table(&Hmtx::new(vec![LongMetric::new(500, -1), LongMetric::new(0x1234, 2)], Vec::new())).unwrap();
        assert_eq!(bytes, [1, 0xf4, 0xff, 0xff, 0x12, 0x34, 0, 2]);
    }
}
