//! Writing the completed font: original tables copied, per-glyph tables extended, new glyphs
//! appended after the original ones (original glyph ids never change).
//!
//! The outline table is the only flavour-specific part: `truetype` appends to glyf/loca (as
//! composites where possible), `cff` appends charstrings to the CFF table.

pub mod cff;
pub mod truetype;

use std::collections::{BTreeMap, HashSet};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use kurbo::{Rect, Shape};
use read_fonts::{FontRef, TableProvider, types::Tag};
use skrifa::GlyphId;
use write_fonts::FontBuilder;

use crate::compose::ComposedGlyph;
use crate::error::{Error, Result};
use crate::font::{Flavor, SourceFont, median};
use crate::plan::Plan;

#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    /// Always write simple (flattened) glyphs instead of composites (TrueType only; CFF is always flat).
    pub flatten: bool,
    /// Write a companion font (`--split-output`): the source's .notdef and the new glyphs only,
    /// flattened, with the same metrics, names and vertical data, and the family renamed
    /// "<family> Ext"; for a font stack next to a full font. Layout tables are not carried over.
    pub companion: bool,
    /// head.modified, in seconds since 1970 (SOURCE_DATE_EPOCH); `None` keeps the source's value.
    pub modified: Option<u64>,
}

/// What the writer did, for the report.
#[derive(Debug, Default, serde::Serialize)]
pub struct WriteSummary {
    pub glyphs_before: usize,
    pub glyphs_after: usize,
    pub composites: usize,
    pub warnings: Vec<String>,
}

/// Tables a companion font copies from the source as they are (no glyph references in them).
const COMPANION_COPIED: &[&[u8; 4]] = &[b"gasp", b"BASE", b"prep", b"fpgm", b"cvt "];

/// The source's name table with " Ext" appended to the family names (IDs 1, 4, 16, 18, 21) and
/// "-Ext" to the PostScript name (ID 6) and unique ID (3), so the companion installs beside it.
fn companion_name(f: &FontRef<'_>) -> std::result::Result<Vec<u8>, String> {
    use write_fonts::from_obj::ToOwnedTable;
    let name = f.name().map_err(|e| format!("bad 'name' table: {e}"))?;
    let mut owned: write_fonts::tables::name::Name = name.to_owned_table();
    for rec in owned.name_record.iter_mut() {
        let id = rec.name_id.to_u16();
        let suffix = match id {
            1 | 4 | 16 | 18 | 21 => " Ext",
            3 | 6 => "-Ext",
            _ => continue,
        };
        let s: String = format!("{}{suffix}", rec.string.as_str());
        rec.string = s.into();
    }
    write_fonts::dump_table(&owned).map_err(|e| format!("name: {e}"))
}

/// Tables that hold one entry per glyph and that the tool cannot extend: dropped with a warning.
const DROPPED: &[(&[u8; 4], &str)] = &[
    (b"hdmx", "device metrics per glyph"),
    (b"LTSH", "linear threshold per glyph"),
    (b"VDMX", "device metrics"),
    (b"DSIG", "a signature cannot survive any change"),
];

fn be16(d: &[u8], off: usize) -> Option<u16> {
    d.get(off..off + 2).map(|b| u16::from_be_bytes([b[0], b[1]]))
}
fn put16(d: &mut [u8], off: usize, v: u16) {
    if let Some(b) = d.get_mut(off..off + 2) {
        b.copy_from_slice(&v.to_be_bytes());
    }
}

/// Glyph name for a new glyph: `uniXXXX`/`uXXXXX` for characters, `fc.ids.N` for intermediates.
pub fn glyph_name(target: Option<char>, item: usize) -> String {
    match target {
        Some(c) if (c as u32) <= 0xFFFF => format!("uni{:04X}", c as u32),
        Some(c) => format!("u{:05X}", c as u32),
        None => format!("fc.ids.{item}"),
    }
}

/// Builds the completed font in memory.
pub fn build_font(font: &SourceFont, plan: &Plan, glyphs: &[ComposedGlyph], opts: &WriteOptions) -> Result<(Vec<u8>, WriteSummary)> {
    let f = font.font_ref();
    let werr = |m: String| Error::write(&font.path, m);
    // Intermediates are composed inline: only encoded items become glyphs, in gid order.
    let glyphs: Vec<&ComposedGlyph> = glyphs.iter().filter(|g| g.gid.is_some()).collect();
    let glyphs = glyphs.as_slice();
    let n_old = font.num_glyphs as usize;
    // Glyphs of the source kept in the output: all of them, or .notdef for a companion font.
    let keep = if opts.companion { 1 } else { n_old };
    let n_new = keep + glyphs.len();
    let out_gid = |k: usize| GlyphId::new((keep + k) as u32);
    if n_new > crate::plan::MAX_GLYPHS {
        return Err(werr(format!("{n_new} glyphs exceed the 65,535-glyph limit")));
    }
    let mut summary = WriteSummary { glyphs_before: keep, glyphs_after: n_new, ..Default::default() };
    let mut builder = FontBuilder::new();
    let mut replaced: HashSet<Tag> = HashSet::new();

    // Metrics of the new glyphs follow the font's ideographs.
    let em = font.em_box();
    let advance = em.width().round().clamp(0.0, u16::MAX as f64) as u16;
    let vert = VerticalStyle::measure(font);

    // Outlines.
    let bboxes: Vec<Rect>;
    match font.flavor {
        Flavor::TrueType => {
            let out = truetype::build_glyf(&f, keep as u16, glyphs, opts.flatten || opts.companion).map_err(werr)?;
            bboxes = out.bboxes.clone();
            summary.composites = out.composites;
            builder.add_raw(Tag::new(b"glyf"), out.glyf);
            builder.add_raw(Tag::new(b"loca"), out.loca);
            replaced.extend([Tag::new(b"glyf"), Tag::new(b"loca")]);
            // maxp v1.0 maxima.
            let mut maxp = font.table(b"maxp").unwrap_or_default().to_vec();
            put16(&mut maxp, 4, n_new as u16);
            if maxp.len() >= 32 {
                put16(&mut maxp, 6, out.max_points);
                put16(&mut maxp, 8, out.max_contours);
                put16(&mut maxp, 10, out.max_composite_points);
                put16(&mut maxp, 12, out.max_composite_contours);
                put16(&mut maxp, 28, out.max_component_elements);
                put16(&mut maxp, 30, out.max_component_depth);
            }
            builder.add_raw(Tag::new(b"maxp"), maxp);
        }
        Flavor::Cff => {
            let cff = cff_outlines(font, plan, glyphs, advance, keep)?;
            bboxes = glyphs.iter().map(|g| round_rect(g.outline.bounding_box())).collect();
            builder.add_raw(Tag::new(b"CFF "), cff);
            replaced.insert(Tag::new(b"CFF "));
            let mut maxp = font.table(b"maxp").unwrap_or_default().to_vec();
            put16(&mut maxp, 4, n_new as u16);
            builder.add_raw(Tag::new(b"maxp"), maxp);
            if let Some(vorg) = font.table(b"VORG") {
                let base: Vec<u8> = if opts.companion {
                    // Version 1.0, the source's default origin, no per-glyph records.
                    let mut v = vorg.get(..6).unwrap_or(&[0, 1, 0, 0, 0, 0]).to_vec();
                    v.extend_from_slice(&[0, 0]);
                    v
                } else {
                    vorg.to_vec()
                };
                let origins: Vec<(u16, i16)> = (0..glyphs.len()).map(|k| (out_gid(k).to_u32() as u16, vert.origin_y.round() as i16)).collect();
                let v = cff::extend_vorg(&base, &origins).map_err(|e| werr(format!("VORG: {e}")))?;
                builder.add_raw(Tag::new(b"VORG"), v);
                replaced.insert(Tag::new(b"VORG"));
            }
        }
    }
    replaced.insert(Tag::new(b"maxp"));

    // head: long loca for TrueType, union bbox, optional timestamp.
    let mut head = font.table(b"head").unwrap_or_default().to_vec();
    if head.len() < 54 {
        return Err(werr("'head' table too short".into()));
    }
    if font.flavor == Flavor::TrueType {
        put16(&mut head, 50, 1);
    }
    let all = bboxes.iter().fold(None::<Rect>, |acc, b| Some(acc.map_or(*b, |a| a.union(*b))));
    if let Some(b) = all {
        let get = |o| be16(&head, o).unwrap_or(0) as i16;
        let (x0, y0, x1, y1) = (get(36).min(b.x0 as i16), get(38).min(b.y0 as i16), get(40).max(b.x1 as i16), get(42).max(b.y1 as i16));
        for (o, v) in [(36, x0), (38, y0), (40, x1), (42, y1)] {
            put16(&mut head, o, v as u16);
        }
    }
    if let Some(secs) = opts.modified {
        let mac = secs.saturating_add(2_082_844_800);
        head[28..36].copy_from_slice(&mac.to_be_bytes());
    }
    builder.add_raw(Tag::new(b"head"), head);
    replaced.insert(Tag::new(b"head"));

    // hmtx/hhea.
    let (hmtx, hstats) = extend_metrics(&f, false, keep, glyphs.iter().zip(&bboxes).map(|(_, b)| (advance, b.x0.round() as i16, b.x1.round() as i16)))
        .map_err(werr)?;
    builder.add_raw(Tag::new(b"hmtx"), hmtx);
    let mut hhea = font.table(b"hhea").unwrap_or_default().to_vec();
    update_hea(&mut hhea, &hstats, n_new);
    builder.add_raw(Tag::new(b"hhea"), hhea);
    replaced.extend([Tag::new(b"hmtx"), Tag::new(b"hhea")]);

    // vmtx/vhea when present: top side bearing from the font's vertical origin.
    if font.table(b"vmtx").is_some() && font.table(b"vhea").is_some() {
        let vadv = vert.advance.round().clamp(0.0, u16::MAX as f64) as u16;
        let rows = bboxes.iter().map(|b| {
            let tsb = (vert.origin_y - b.y1).round() as i16;
            (vadv, tsb, (vert.origin_y - b.y0).round() as i16)
        });
        let (vmtx, vstats) = extend_metrics(&f, true, keep, rows).map_err(werr)?;
        builder.add_raw(Tag::new(b"vmtx"), vmtx);
        let mut vhea = font.table(b"vhea").unwrap_or_default().to_vec();
        update_hea(&mut vhea, &vstats, n_new);
        builder.add_raw(Tag::new(b"vhea"), vhea);
        replaced.extend([Tag::new(b"vmtx"), Tag::new(b"vhea")]);
    }

    // cmap: every original mapping plus the new characters; format 14 kept.
    let mut mappings: BTreeMap<u32, GlyphId> = if opts.companion { BTreeMap::new() } else { font.cmap() };
    let mut new_cps = Vec::new();
    for (k, g) in glyphs.iter().enumerate() {
        if let Some(c) = plan.items[g.item].target {
            mappings.insert(c as u32, out_gid(k));
            new_cps.push(c as u32);
        }
    }
    builder.add_raw(Tag::new(b"cmap"), build_cmap(&f, &mappings).map_err(werr)?);
    replaced.insert(Tag::new(b"cmap"));

    // post: names for the new glyphs when the font has names.
    if let Some(post) = font.table(b"post") {
        let (p, warn) = extend_post(&f, post, plan, glyphs, keep, opts.companion && font.flavor == Flavor::TrueType).map_err(werr)?;
        if let Some(w) = warn {
            summary.warnings.push(w);
        }
        builder.add_raw(Tag::new(b"post"), p);
        replaced.insert(Tag::new(b"post"));
    }

    // OS/2 Unicode ranges and char indices.
    if let Some(os2) = font.table(b"OS/2") {
        let mut os2 = os2.to_vec();
        if os2.len() >= 68 && !new_cps.is_empty() {
            let r2 = u32::from_be_bytes([os2[46], os2[47], os2[48], os2[49]]);
            let mut bits = r2 | (1 << (59 - 32)); // bit 59: CJK Unified Ideographs
            if new_cps.iter().any(|&c| c > 0xFFFF) {
                bits |= 1 << (57 - 32); // bit 57: non-plane 0
            }
            os2[46..50].copy_from_slice(&bits.to_be_bytes());
            let first = mappings.keys().next().copied().unwrap_or(0).min(0xFFFF) as u16;
            let last = mappings.keys().next_back().copied().unwrap_or(0).min(0xFFFF) as u16;
            put16(&mut os2, 64, first);
            put16(&mut os2, 66, last);
        }
        builder.add_raw(Tag::new(b"OS/2"), os2);
        replaced.insert(Tag::new(b"OS/2"));
    }

    if opts.companion {
        if font.table(b"name").is_some() {
            builder.add_raw(Tag::new(b"name"), companion_name(&f).map_err(werr)?);
            replaced.insert(Tag::new(b"name"));
        }
    }

    // Everything else is copied; per-glyph tables we cannot extend are dropped.
    for rec in f.table_directory().table_records() {
        let tag = rec.tag();
        if replaced.contains(&tag) {
            continue;
        }
        if opts.companion && !COMPANION_COPIED.iter().any(|t| Tag::new(t) == tag) {
            summary.warnings.push(format!("companion font: '{tag}' not carried over (it describes the source's glyphs)"));
            continue;
        }
        if let Some((_, why)) = DROPPED.iter().find(|(t, _)| Tag::new(t) == tag) {
            if !glyphs.is_empty() || tag == Tag::new(b"DSIG") {
                summary.warnings.push(format!("dropped '{tag}' table ({why})"));
                continue;
            }
        }
        if let Some(d) = f.table_data(tag) {
            builder.add_raw(tag, d.as_bytes().to_vec());
        }
    }
    Ok((builder.build(), summary))
}

/// Extends the CFF table with the new glyphs (always flattened: CFF has no composites). A CID-keyed
/// glyph takes the FD of its main part, the one covering the largest area once placed.
fn cff_outlines(font: &SourceFont, plan: &Plan, glyphs: &[&ComposedGlyph], advance: u16, keep: usize) -> Result<Vec<u8>> {
    let bad = |e: String| Error::bad_font(&font.path, format!("CFF: {e}"));
    let cff = font.table(b"CFF ").ok_or_else(|| Error::bad_font(&font.path, "missing 'CFF ' table"))?;
    let fd_select = cff::fd_select(cff).map_err(bad)?;
    let names: Vec<String> = glyphs.iter().map(|g| glyph_name(plan.items[g.item].target, g.item)).collect();
    let n_old = font.num_glyphs as usize;
    let mut fds: Vec<Option<u16>> = Vec::with_capacity(glyphs.len());
    for g in glyphs {
        let main = g.components.iter().max_by(|a, b| a.1.determinant().abs().total_cmp(&b.1.determinant().abs())).map(|c| c.0.to_u32() as usize);
        let fd = match (&fd_select, main) {
            (Some(sel), Some(gid)) if gid < n_old => sel.get(gid).copied(),
            (Some(_), Some(gid)) => fds.get(gid - n_old).copied().flatten(),
            _ => None,
        };
        fds.push(fd);
    }
    let new: Vec<cff::NewCffGlyph<'_>> = glyphs
        .iter()
        .zip(&names)
        .zip(&fds)
        .map(|((g, name), fd)| cff::NewCffGlyph { name, outline: &g.outline, advance, fd: *fd })
        .collect();
    let out = if keep < n_old { cff::extend_cff_keeping(cff, keep, &new) } else { cff::extend_cff(cff, &new) };
    out.map_err(|e| Error::write(&font.path, format!("CFF: {e}")))
}

fn round_rect(r: Rect) -> Rect {
    Rect::new(r.x0.floor(), r.y0.floor(), r.x1.ceil(), r.y1.ceil())
}


/// The vertical metrics new glyphs get: the medians over the font's URO ideographs.
struct VerticalStyle {
    advance: f64,
    /// Vertical origin y (top of the vertical em box): yMax + tsb of ideographs.
    origin_y: f64,
}

impl VerticalStyle {
    fn measure(font: &SourceFont) -> VerticalStyle {
        let em = font.em_box();
        let f = font.font_ref();
        let mut adv = Vec::new();
        let mut origin = Vec::new();
        if let Ok(vmtx) = f.vmtx() {
            let cmap = font.cmap();
            for (i, (_, gid)) in cmap.range(0x4E00..=0x9FFF).enumerate() {
                if i % 7 != 0 {
                    continue;
                }
                let idx = gid.to_u32() as usize;
                let m = vmtx.v_metrics();
                let (a, tsb) = match m.get(idx) {
                    Some(lm) => (lm.advance(), lm.side_bearing()),
                    None => (
                        m.last().map(|l| l.advance()).unwrap_or(0),
                        vmtx.top_side_bearings().get(idx - m.len()).map(|v| v.get()).unwrap_or(0),
                    ),
                };
                adv.push(a as f64);
                if let Ok(o) = font.outline(*gid) {
                    if !o.elements().is_empty() {
                        origin.push(o.bounding_box().y1 + tsb as f64);
                    }
                }
            }
        }
        if let Some(vorg) = font.table(b"VORG") {
            // CFF fonts: the default vertical origin is authoritative.
            if let Some(d) = be16(vorg, 4) {
                origin = vec![d as i16 as f64];
            }
        }
        VerticalStyle {
            advance: median(&mut adv).unwrap_or(em.height()),
            origin_y: median(&mut origin).unwrap_or(em.y1),
        }
    }
}

/// Statistics for hhea/vhea.
struct HeaStats {
    advance_max: u16,
    min_lead: i16,
    min_trail: i16,
    max_extent: i16,
}

/// Rebuilds hmtx (or vmtx) with one long metric per glyph: original values kept, new rows
/// `(advance, leading bearing, trailing extent)` appended, where the extent is xMax (or, for
/// vertical, the distance from the origin to yMin) used for the trailing bearing.
fn extend_metrics(
    f: &FontRef<'_>,
    vertical: bool,
    n_old: usize,
    new: impl Iterator<Item = (u16, i16, i16)>,
) -> std::result::Result<(Vec<u8>, HeaStats), String> {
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
    let hea = if vertical { f.table_data(Tag::new(b"vhea")) } else { f.table_data(Tag::new(b"hhea")) }.map(|d| d.as_bytes().to_vec()).unwrap_or_default();
    let mut stats = HeaStats {
        advance_max: be16(&hea, 10).unwrap_or(0),
        min_lead: be16(&hea, 12).unwrap_or(0) as i16,
        min_trail: be16(&hea, 14).unwrap_or(0) as i16,
        max_extent: be16(&hea, 16).unwrap_or(0) as i16,
    };
    let mut out = Vec::with_capacity((n_old + 64) * 4);
    let last_adv = long.last().map(|m| m.0).unwrap_or(0);
    for i in 0..n_old {
        let (a, b) = match long.get(i) {
            Some(m) => *m,
            None => (last_adv, short.get(i - long.len()).copied().unwrap_or(0)),
        };
        out.extend_from_slice(&a.to_be_bytes());
        out.extend_from_slice(&b.to_be_bytes());
    }
    for (a, lead, extent) in new {
        out.extend_from_slice(&a.to_be_bytes());
        out.extend_from_slice(&lead.to_be_bytes());
        stats.advance_max = stats.advance_max.max(a);
        stats.min_lead = stats.min_lead.min(lead);
        if vertical {
            // extent here is the distance from the origin to yMin: bottom bearing = advance - it.
            stats.min_trail = stats.min_trail.min((a as i32 - extent as i32).clamp(-32768, 32767) as i16);
            stats.max_extent = stats.max_extent.max(extent);
        } else {
            stats.min_trail = stats.min_trail.min((a as i32 - extent as i32).clamp(-32768, 32767) as i16);
            stats.max_extent = stats.max_extent.max(extent);
        }
    }
    Ok((out, stats))
}

fn update_hea(hea: &mut [u8], s: &HeaStats, n_metrics: usize) {
    put16(hea, 10, s.advance_max);
    put16(hea, 12, s.min_lead as u16);
    put16(hea, 14, s.min_trail as u16);
    put16(hea, 16, s.max_extent as u16);
    put16(hea, 34, n_metrics as u16);
}

/// cmap with format 4 + 12 subtables (Unicode and Windows platforms) from `mappings`, plus the
/// source's format 14 (variation sequences) subtable when it has one.
fn build_cmap(f: &FontRef<'_>, mappings: &BTreeMap<u32, GlyphId>) -> std::result::Result<Vec<u8>, String> {
    use write_fonts::from_obj::ToOwnedTable;
    use write_fonts::tables::cmap::{Cmap, CmapSubtable, EncodingRecord, PlatformId};
    let pairs = mappings.iter().filter_map(|(&cp, &g)| Some((char::from_u32(cp)?, g)));
    let mut cmap = Cmap::from_mappings(pairs).map_err(|e| format!("cmap: {e}"))?;
    if let Ok(src) = f.cmap() {
        let uvs = src.encoding_records().iter().find_map(|r| match r.subtable(src.offset_data()) {
            Ok(read_fonts::tables::cmap::CmapSubtable::Format14(t)) => Some(t),
            _ => None,
        });
        if let Some(t) = uvs {
            let owned: write_fonts::tables::cmap::Cmap14 = t.to_owned_table();
            cmap.encoding_records.push(EncodingRecord::new(PlatformId::Unicode, 5, CmapSubtable::Format14(owned)));
            cmap.encoding_records.sort_by_key(|r| (r.platform_id as u16, r.encoding_id));
        }
    }
    write_fonts::dump_table(&cmap).map_err(|e| format!("cmap: {e}"))
}

/// post format 2 gets names for the new glyphs (uniXXXX, uXXXXX, fc.ids.N); other formats are copied.
/// When the names no longer fit format 2 (the name index is 16-bit), the table becomes format 3.
fn extend_post(f: &FontRef<'_>, raw: &[u8], plan: &Plan, glyphs: &[&ComposedGlyph], keep: usize, always_names: bool) -> std::result::Result<(Vec<u8>, Option<String>), String> {
    let post = f.post().map_err(|e| format!("bad 'post' table: {e}"))?;
    let has_names = post.version() == read_fonts::types::Version16Dot16::VERSION_2_0;
    if !(has_names || always_names) || glyphs.is_empty() {
        return Ok((raw.to_vec(), None));
    }
    let n_old = keep as u16;
    // `Post::glyph_name` scans the string data from its start on every call (quadratic: 20% of a
    // whole LXGW WenKai completion): read the strings once.
    let strings: Vec<&str> = post.string_data().map(|d| d.iter().map_while(|s| s.ok()).map(|s| s.as_str()).collect()).unwrap_or_default();
    let index = post.glyph_name_index();
    let old_name = |g: u16| -> Option<&str> {
        let idx = index?.get(g as usize)?.get() as usize;
        let std = read_fonts::tables::post::DEFAULT_GLYPH_NAMES;
        if idx < std.len() { std.get(idx).copied() } else { strings.get(idx - std.len()).copied() }
    };
    let mut names: Vec<String> = (0..n_old)
        .map(|g| match old_name(g) {
            Some(n) if has_names => n.to_string(),
            _ if g == 0 => ".notdef".to_string(),
            _ => format!("glyph{g:05}"),
        })
        .collect();
    let mut used: HashSet<String> = names.iter().cloned().collect();
    for g in glyphs {
        let mut name = glyph_name(plan.items[g.item].target, g.item);
        let mut k = 1;
        while used.contains(&name) {
            name = format!("{}.fc{k}", glyph_name(plan.items[g.item].target, g.item));
            k += 1;
        }
        used.insert(name.clone());
        names.push(name);
    }
    let std_names: HashSet<&str> = read_fonts::tables::post::DEFAULT_GLYPH_NAMES.iter().copied().collect();
    let custom = names.iter().filter(|n| !std_names.contains(n.as_str())).count();
    if custom + 258 > u16::MAX as usize {
        let mut v3 = raw[..32.min(raw.len())].to_vec();
        v3[0..4].copy_from_slice(&0x0003_0000u32.to_be_bytes());
        return Ok((v3, Some(format!("post: {} glyph names do not fit format 2; written as format 3 (no names)", names.len()))));
    }
    let table = write_fonts::tables::post::Post::new_v2(names.iter().map(|s| s.as_str()));
    let mut bytes = write_fonts::dump_table(&table).map_err(|e| format!("post: {e}"))?;
    // Keep the source's header fields (italic angle, underline, fixed pitch, memory hints).
    if raw.len() >= 32 && bytes.len() >= 32 {
        bytes[4..32].copy_from_slice(&raw[4..32]);
    }
    Ok((bytes, None))
}

/// Writes `bytes` to `out` atomically: a temporary file in the same directory, then a rename. The
/// input file is never the output, and a failed run leaves no file behind.
pub fn write_atomically(input: &Path, out: &Path, bytes: &[u8]) -> Result<()> {
    let same = match (std::fs::canonicalize(input), std::fs::canonicalize(out)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(Error::Usage(format!("{}: refusing to overwrite the input font", out.display())));
    }
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    let name = out.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.fontcomplete-{}.tmp", std::process::id()));
    let io = |source| Error::Io { path: out.to_path_buf(), source };
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, out)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}
