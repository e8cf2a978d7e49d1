//! `gvar` and `HVAR` of a completed variable font.
//!
//! **gvar.** The source's glyph variation data is copied byte for byte, glyph by glyph, with its
//! shared tuples (each original glyph keeps exactly its deltas); the new glyphs' data is appended.
//! Each new glyph's deltas are solved from its masters ([`DesignSpace::solve`]) and encoded with
//! write-fonts' gvar builder, one glyph at a time: a one-glyph table has no shared tuples (each
//! peak is used once), so its glyph data stands alone and is taken out of the built table as it
//! is. Rebuilding the whole table with the builder would re-encode every original glyph, whose
//! sparse point sets (interpolated by IUP) the builder takes only with the inferred values of the
//! omitted points: the originals would not stay as the designer's tools wrote them.
//! Offsets are always written long.
//!
//! **HVAR.** Extended, not dropped: every new glyph's advance varies as a reference ideograph's of
//! the same default advance does (new glyphs take the font's ideographic advance). Glyph-indexed
//! advance deltas (no mapping) get a copy of the reference glyph's delta-set row per new glyph; a
//! mapped one, the reference glyph's map entry. Side-bearing mappings are left out (optional;
//! the new glyphs' side bearings follow their outlines' deltas), said in the summary.

use read_fonts::{FontRead, FontRef, TableProvider};
use skrifa::GlyphId;
use write_fonts::from_obj::ToOwnedTable;
use write_fonts::tables::gvar::{GlyphDelta, GlyphDeltas, GlyphVariations, Gvar};
use write_fonts::tables::variations::{DeltaSetIndexMap, Tent};
use write_fonts::types::F2Dot14;

use crate::font::design::{DesignSpace, Region, tents};

/// One new glyph's points at the default, then at each master, as the glyph is written (a
/// simple glyph's points, or one point per component of a composite: its offset), and its
/// advance at each; the four phantom points of gvar (origin, advance, top, bottom) are added
/// from the advance (the vertical pair does not vary: the vertical advance and origin stay the
/// default's). Integer font units: what the glyph's data holds.
pub(crate) struct NewVariation {
    pub points: Vec<Vec<[i16; 2]>>,
    pub advances: Vec<f64>,
}

impl NewVariation {
    /// Version `k` (0: the default) as gvar numbers its points.
    fn version(&self, k: usize) -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = self.points[k].iter().map(|p| (p[0] as f64, p[1] as f64)).collect();
        v.extend([(0.0, 0.0), (self.advances[k], 0.0), (0.0, 0.0), (0.0, 0.0)]);
        v
    }
}

/// How far (share of the em, any coordinate) a master may be from the interpolation of its
/// neighbours and still be left out of a glyph's variation data ([`pruned_tents`]).
pub(crate) const PRUNE_TOLERANCE: f64 = 0.005;

/// On one axis, the masters a glyph needs: a master within `tol` font units of what its
/// neighbours (the default as the inner one) interpolate to at its position is left out, one at
/// a time, and the glyph's deltas are stored on tents between the masters that remain (a glyph
/// whose parts are placed alike at every weight keeps the outermost masters only). Returns
/// (region, deltas) per kept master.
fn pruned_tents(at: &[f32], default: &[(f64, f64)], masters: &[Vec<(f64, f64)>], tol: f64) -> Vec<(Region, Vec<(f64, f64)>)> {
    let mut keep: Vec<usize> = (0..at.len()).collect();
    'prune: loop {
        for idx in 0..keep.len() {
            let k = keep[idx];
            let p = at[k];
            let same_side = |i: &usize| (at[*i] > 0.0) == (p > 0.0);
            let (outer, inner) = if p > 0.0 {
                (keep.get(idx + 1).copied(), idx.checked_sub(1).map(|i| keep[i]).filter(same_side))
            } else {
                (idx.checked_sub(1).map(|i| keep[i]), keep.get(idx + 1).copied().filter(same_side))
            };
            let Some(outer) = outer else { continue };
            let (pi, vi) = inner.map_or((0.0, default), |i| (at[i], &masters[i][..]));
            let t = ((p - pi) / (at[outer] - pi)) as f64;
            let fits = masters[k].iter().zip(vi).zip(&masters[outer]).all(|((m, a), b)| {
                (m.0 - (a.0 + t * (b.0 - a.0))).abs() <= tol && (m.1 - (a.1 + t * (b.1 - a.1))).abs() <= tol
            });
            if fits {
                keep.remove(idx);
                continue 'prune;
            }
        }
        break;
    }
    let pos: Vec<f32> = keep.iter().map(|&k| at[k]).collect();
    tents(&pos).into_iter().zip(keep.iter().map(|&k| masters[k].iter().zip(default).map(|(m, d)| (m.0 - d.0, m.1 - d.1)).collect())).collect()
}

/// The glyph variation data of one new glyph (empty when nothing varies).
fn glyph_data(space: &DesignSpace, v: &NewVariation, tol: f64) -> Result<Vec<u8>, String> {
    let default = v.version(0);
    let masters: Vec<Vec<(f64, f64)>> = (1..v.points.len()).map(|k| v.version(k)).collect();
    let per_region: Vec<(Region, Vec<(f64, f64)>)> = match &space.positions {
        Some(at) => pruned_tents(at, &default, &masters, tol),
        None => space.regions.iter().cloned().zip(space.solve(&default, &masters).map_err(|e| e.to_string())?).collect(),
    };
    let mut tuples = Vec::new();
    for (region, d) in &per_region {
        let rounded: Vec<(i16, i16)> = d.iter().map(|&(x, y)| (x.round().clamp(-32768.0, 32767.0) as i16, y.round().clamp(-32768.0, 32767.0) as i16)).collect();
        if rounded.iter().all(|&(x, y)| x == 0 && y == 0) {
            continue;
        }
        let tents = region.iter().map(|&(s, p, e)| Tent::new(F2Dot14::from_f32(p), Some((F2Dot14::from_f32(s), F2Dot14::from_f32(e))))).collect();
        // Every point stored: IUP (leaving out the points interpolation infers, within half a
        // unit) was tried and saved 0.1 % on the fixture's completion: an ideograph's points
        // are mostly corners whose deltas no neighbour predicts.
        tuples.push(GlyphDeltas::new(tents, rounded.into_iter().map(|(x, y)| GlyphDelta::required(x, y)).collect()));
    }
    if tuples.is_empty() {
        return Ok(Vec::new());
    }
    let one = Gvar::new(vec![GlyphVariations::new(GlyphId::new(0), tuples)], space.axes.len() as u16).map_err(|e| format!("gvar: {e:?}"))?;
    let bytes = write_fonts::dump_table(&one).map_err(|e| format!("gvar: {e}"))?;
    let table = read_fonts::tables::gvar::Gvar::read(read_fonts::FontData::new(&bytes)).map_err(|e| format!("gvar: {e}"))?;
    if table.shared_tuple_count() != 0 {
        return Err("gvar: a one-glyph table with shared tuples".into());
    }
    Ok(table.data_for_gid(GlyphId::new(0)).map_err(|e| format!("gvar: {e}"))?.map_or_else(Vec::new, |d| d.as_bytes().to_vec()))
}

/// The output's gvar: the source's glyphs `0..keep` as they are, then `new` (one per new glyph,
/// `None`: no variation data).
pub(crate) fn build_gvar(font: &FontRef<'_>, keep: usize, space: &DesignSpace, new: &[Option<NewVariation>]) -> Result<Vec<u8>, String> {
    let tol = PRUNE_TOLERANCE * font.head().map_or(1000.0, |h| h.units_per_em() as f64);
    use rayon::prelude::*;
    let axis_count = space.axes.len() as u16;
    let (shared, shared_count, old): (Vec<u8>, u16, Vec<Vec<u8>>) = match font.gvar() {
        Ok(g) => {
            let count = g.shared_tuple_count();
            let off = g.shared_tuples_offset().to_u32() as usize;
            let len = count as usize * axis_count as usize * 2;
            let shared = g.as_bytes().get(off..off + len).ok_or("bad 'gvar' table: shared tuples past its end")?.to_vec();
            let old = (0..keep as u32)
                .map(|i| g.data_for_gid(GlyphId::new(i)).map(|d| d.map_or_else(Vec::new, |d| d.as_bytes().to_vec())).map_err(|e| format!("bad 'gvar' data of glyph {i}: {e}")))
                .collect::<Result<Vec<_>, String>>()?;
            (shared, count, old)
        }
        Err(_) => (Vec::new(), 0, vec![Vec::new(); keep]),
    };
    let fresh: Vec<Vec<u8>> = new.par_iter().map(|v| v.as_ref().map_or(Ok(Vec::new()), |v| glyph_data(space, v, tol))).collect::<Result<_, String>>()?;
    let n = old.len() + fresh.len();
    if n > u16::MAX as usize {
        return Err(format!("gvar: {n} glyphs"));
    }
    let header = 20 + 4 * (n + 1);
    let data_start = (header + shared.len()).next_multiple_of(4);
    let mut out = Vec::with_capacity(data_start + old.iter().chain(&fresh).map(|d| d.len() + 1).sum::<usize>());
    out.extend(1u16.to_be_bytes());
    out.extend(0u16.to_be_bytes());
    out.extend(axis_count.to_be_bytes());
    out.extend(shared_count.to_be_bytes());
    out.extend((header as u32).to_be_bytes());
    out.extend((n as u16).to_be_bytes());
    out.extend(1u16.to_be_bytes()); // long offsets
    out.extend((data_start as u32).to_be_bytes());
    let mut offset = 0u32;
    for d in old.iter().chain(&fresh) {
        out.extend(offset.to_be_bytes());
        // Each glyph's data starts on an even offset (what short offsets would need; readers
        // of long offsets do not care).
        offset += d.len().next_multiple_of(2) as u32;
    }
    out.extend(offset.to_be_bytes());
    out.extend(&shared);
    out.resize(data_start, 0);
    for d in old.iter().chain(&fresh) {
        out.extend(d);
        if d.len() % 2 != 0 {
            out.push(0);
        }
    }
    Ok(out)
}

/// The output's HVAR: the source's, with `added` new glyphs (ids `keep..`) varying as `reference`
/// does. Returns the table and what was left out.
pub(crate) fn extend_hvar(font: &FontRef<'_>, keep: usize, added: usize, reference: GlyphId) -> Result<(Vec<u8>, Option<String>), String> {
    let source = font.hvar().map_err(|e| format!("bad 'HVAR' table: {e}"))?;
    let mut hvar: write_fonts::tables::hvar::Hvar = source.to_owned_table();
    let r = reference.to_u32() as usize;
    match hvar.advance_width_mapping.as_mut() {
        None => {
            let store = &mut hvar.item_variation_store;
            let data = store.item_variation_data.get_mut(0).and_then(|d| d.as_mut()).ok_or("'HVAR' without item variation data")?;
            let long = data.word_delta_count & 0x8000 != 0;
            let words = (data.word_delta_count & 0x7FFF) as usize;
            let regions = data.region_indexes.len();
            let row = words * if long { 4 } else { 2 } + (regions - words.min(regions)) * if long { 2 } else { 1 };
            if (data.item_count as usize) < keep || r >= data.item_count as usize {
                return Err(format!("'HVAR' has {} advance rows for {keep} glyphs", data.item_count));
            }
            if data.item_count as usize + added > u16::MAX as usize {
                return Err("'HVAR': too many advance rows".into());
            }
            // Rows past the glyphs (none in a well-formed font) would be read as the new glyphs'.
            data.item_count = keep as u16;
            data.delta_sets.truncate(keep * row);
            let copy = data.delta_sets[r * row..(r + 1) * row].to_vec();
            for _ in 0..added {
                data.delta_sets.extend_from_slice(&copy);
            }
            data.item_count += added as u16;
        }
        Some(map) => extend_map(map, keep, added, r)?,
    }
    let note = (hvar.lsb_mapping.is_some() || hvar.rsb_mapping.is_some()).then(|| "'HVAR': side-bearing mappings left out (optional; outlines' deltas move the side bearings)".to_string());
    hvar.lsb_mapping = None.into();
    hvar.rsb_mapping = None.into();
    let bytes = write_fonts::dump_table(&hvar).map_err(|e| format!("HVAR: {e}"))?;
    Ok((bytes, note))
}

/// A delta-set index map extended to `keep + added` entries: glyphs the map did not cover take
/// its last entry (what readers give them), the new ones `reference`'s.
fn extend_map(map: &mut DeltaSetIndexMap, keep: usize, added: usize, reference: usize) -> Result<(), String> {
    let (format, count, data) = match map {
        DeltaSetIndexMap::Format0(m) => (m.entry_format, m.map_count as usize, &mut m.map_data),
        DeltaSetIndexMap::Format1(m) => (m.entry_format, m.map_count as usize, &mut m.map_data),
    };
    let size = ((format.bits() & 0x30) >> 4) as usize + 1;
    if count == 0 || data.len() < count * size {
        return Err("bad 'HVAR' advance mapping".into());
    }
    data.truncate(count * size);
    let entry = |k: usize| data[k.min(count - 1) * size..(k.min(count - 1) + 1) * size].to_vec();
    let (last, refe) = (entry(count - 1), entry(reference));
    for _ in count..keep {
        data.extend_from_slice(&last);
    }
    data.truncate(keep * size);
    for _ in 0..added {
        data.extend_from_slice(&refe);
    }
    let total = keep + added;
    match map {
        DeltaSetIndexMap::Format0(m) if total <= u16::MAX as usize => m.map_count = total as u16,
        DeltaSetIndexMap::Format0(_) => return Err("'HVAR' advance mapping too long".into()),
        DeltaSetIndexMap::Format1(m) => m.map_count = total as u32,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masters_on_the_line_of_their_neighbours_are_left_out() {
        let at = [0.25, 0.5, 1.0];
        let d = vec![(0.0, 0.0)];
        // x: 0 at the default, 25 at 0.25 (on the line to 0.5), 50 at 0.5, back to 40 at 1.0.
        let ms = vec![vec![(25.0, 0.0)], vec![(50.0, 0.0)], vec![(40.0, 0.0)]];
        let kept = pruned_tents(&at, &d, &ms, 1.0);
        assert_eq!(kept.iter().map(|(r, _)| r[0]).collect::<Vec<_>>(), vec![(0.0, 0.5, 1.0), (0.5, 1.0, 1.0)]);
        assert_eq!(kept[0].1, vec![(50.0, 0.0)]);
        // All on one line: only the outermost master is kept.
        let ms = vec![vec![(10.0, 0.0)], vec![(20.0, 0.5)], vec![(40.0, 1.0)]];
        let kept = pruned_tents(&at, &d, &ms, 1.0);
        assert_eq!(kept.len(), 1);
        assert_eq!(kept[0].0[0], (0.0, 1.0, 1.0));
    }
}
