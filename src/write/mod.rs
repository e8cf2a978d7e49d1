//! Writing the completed font: original tables copied, per-glyph tables extended, new glyphs
//! appended after the original ones (original glyph ids never change).
//!
//! The outline table is the only flavour-specific part: `truetype` appends to glyf/loca (as
//! composites where possible), `cff` appends charstrings to the CFF table. Every other table the
//! writer changes has its own module (`head`, `maxp`, `os2`, `hhea` for hhea/vhea, `hmtx` for
//! hmtx/vmtx, `post`, `cmap`, `name`, `vorg`) with small `apply_*` steps; each says whether it
//! goes through write-fonts' typed table or patches the source's bytes, and why.

mod bytes;
pub mod cff;
mod cmap;
mod head;
mod hhea;
mod hmtx;
mod maxp;
mod name;
mod os2;
mod post;
mod gvar;
mod truetype;
pub mod vorg;

pub use name::Rename;

use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::Arc;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use kurbo::{Affine, BezPath, Rect, Shape};
use read_fonts::{TableProvider, types::Tag};
use skrifa::GlyphId;
use write_fonts::FontBuilder;

use crate::compose::{ComposedGlyph, Drawn};
use bytes::be16;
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
    /// Use every free glyph id even when the glyph names then no longer fit `post` format 2
    /// (written as format 3, no names). By default a font with names keeps them: the plan stops
    /// at the names' room ([`names_room`]).
    pub drop_glyph_names: bool,
    /// head.modified, in seconds since 1970 (SOURCE_DATE_EPOCH); `None` keeps the source's value.
    pub modified: Option<u64>,
    /// A new family name (`--family-name`): every name record that carries the family, full,
    /// PostScript or unique name, and the CFF names; the companion's names derive from it.
    pub rename: Option<Rename>,
    /// Give each harvested form the new glyphs use a glyph of its own, unencoded, so that glyphs
    /// made of forms and parts can be written as composites (`--compact`, with stroke
    /// compensation off: an emboldened part is no affine copy). TrueType only; each form costs a
    /// glyph id ([`forms_needed`]).
    pub share_forms: bool,
    /// A variable font's new glyphs get masters only at the peaks of the font's own regions,
    /// not at its named instances too (`--masters peaks`; `DesignSpace::for_masters`).
    pub peak_masters: bool,
}

/// What the writer did, for the report.
#[derive(Debug, Default, serde::Serialize)]
pub struct WriteSummary {
    pub glyphs_before: usize,
    pub glyphs_after: usize,
    pub composites: usize,
    /// Unencoded glyphs holding shared harvested forms (`share_forms`).
    pub shared_forms: usize,
    pub warnings: Vec<String>,
}

/// Tables a companion font copies from the source as they are (no glyph references in them).
const COMPANION_COPIED: &[&[u8; 4]] = &[b"gasp", b"BASE", b"prep", b"fpgm", b"cvt "];

/// Tables that hold one entry per glyph and that the tool cannot extend: dropped with a warning.
const DROPPED: &[(&[u8; 4], &str)] = &[
    (b"hdmx", "device metrics per glyph"),
    (b"LTSH", "linear threshold per glyph"),
    (b"VDMX", "device metrics"),
    (b"DSIG", "a signature cannot survive any change"),
    (b"VVAR", "vertical metrics variations per glyph; the rasteriser takes them from gvar's phantom points"),
];

/// Glyph name for a new glyph: `uniXXXX`/`uXXXXX` for characters, `fc.ids.N` for intermediates.
pub(crate) fn glyph_name(target: Option<char>, item: usize) -> String {
    match target {
        Some(c) if (c as u32) <= 0xFFFF => format!("uni{:04X}", c as u32),
        Some(c) => format!("u{:05X}", c as u32),
        None => format!("fc.ids.{item}"),
    }
}

/// How many new glyphs the output of `opts` can hold with every glyph named (`post` format 2
/// holds 65,277 names besides the standard ones, fewer than the 65,535 glyph ids); `None` when it
/// carries no names or `drop_glyph_names` is set. The plan's budget stops there.
pub fn names_room(font: &SourceFont, opts: &WriteOptions) -> Option<usize> {
    if opts.drop_glyph_names {
        return None;
    }
    let keep = if opts.companion { 1 } else { font.num_glyphs as usize };
    let blanks = if opts.companion { companion_blanks(font).len() } else { 0 };
    post::names_room(&font.font_ref(), keep, opts.companion && font.flavor == Flavor::TrueType).map(|r| r.saturating_sub(blanks))
}

/// How many glyphs of the output are not new characters: all of the source's, or for a
/// companion font .notdef and its blanks. The plan's glyph budget starts there.
pub fn glyphs_kept(font: &SourceFont, opts: &WriteOptions) -> usize {
    if opts.companion { 1 + companion_blanks(font).len() } else { font.num_glyphs as usize }
}

/// Gives the encoded glyphs of a companion font the ids the writer gave them (composition
/// numbers new glyphs after the source's; a companion holds .notdef, its blanks, then the new
/// glyphs in the same order) and drops their component lists (a companion's glyphs are
/// flattened: the source's glyphs they are made of are not in it). Run after
/// [`build_font`], so that what is said about the glyphs (the report, the proof pages) names
/// the companion's own glyphs: it named ids past the companion's end, and its proof sheets were
/// blank.
pub fn to_companion_ids(font: &SourceFont, opts: &WriteOptions, glyphs: &mut [ComposedGlyph]) {
    if !opts.companion {
        return;
    }
    let first = glyphs_kept(font, opts) as u32;
    for (k, g) in glyphs.iter_mut().filter(|g| g.gid.is_some()).enumerate() {
        g.gid = Some(GlyphId::new(first + k as u32));
        g.components.clear();
    }
}

/// The harvested forms the writer gives a glyph of its own ([`WriteOptions::share_forms`]): those
/// that at least two of the encoded glyphs among `glyphs` are exact compositions of, each once, in
/// order of first use. A form used once saves nothing (its glyph and a composite of it weigh
/// what the simple glyph does) and would cost a glyph id; forms too large for glyf's coordinates
/// are not shared either. The glyphs of the others stay simple.
fn shared_forms<'a>(glyphs: impl Iterator<Item = &'a ComposedGlyph>) -> Vec<&'a Arc<BezPath>> {
    let mut uses: HashMap<*const BezPath, usize> = HashMap::new();
    let mut order = Vec::new();
    for g in glyphs.filter(|g| g.gid.is_some()) {
        for (d, _) in g.exact.iter().flatten() {
            if let Drawn::Form(f) = d {
                let n = uses.entry(Arc::as_ptr(f)).or_insert(0);
                if *n == 0 {
                    order.push(f);
                }
                *n += 1;
            }
        }
    }
    order.into_iter().filter(|f| uses[&Arc::as_ptr(f)] >= 2 && truetype::fits(f)).collect()
}

/// How many glyphs the writer adds to `glyphs` besides them for `opts`: the shared forms
/// (`share_forms`, TrueType, not a companion font). The pipeline leaves out characters to make
/// room for them.
pub fn forms_needed(font: &SourceFont, glyphs: &[ComposedGlyph], opts: &WriteOptions) -> usize {
    if shares_forms(font, opts) { shared_forms(glyphs.iter()).len() } else { 0 }
}

fn shares_forms(font: &SourceFont, opts: &WriteOptions) -> bool {
    // A variable font's shared forms would need masters of their own (`crate::vary` draws the
    // new characters' glyphs only): their glyphs stay simple there.
    opts.share_forms && font.flavor == Flavor::TrueType && !opts.flatten && !opts.companion && font.design_space().is_none()
}

/// A glyph without ink the writer adds to a companion font: the space and the no-break space,
/// which every font is expected to have (fontbakery whitespace_glyphs FAILs a font without
/// them), with the source's space advance.
struct Blank {
    name: &'static str,
    codepoint: u32,
    advance: u16,
    /// The source space's Font DICT (CID-keyed CFF).
    fd: Option<u16>,
}

/// The companion's blanks, when the source maps U+0020 (or U+00A0): a source without a space has
/// no width to give them, and its companion stays without.
fn companion_blanks(font: &SourceFont) -> Vec<Blank> {
    let cmap = font.cmap();
    let Some(&space) = cmap.get(&0x20).or_else(|| cmap.get(&0xA0)) else { return Vec::new() };
    let advance = font.advance(space).unwrap_or(0.0).round().clamp(0.0, u16::MAX as f32) as u16;
    let fd = font
        .table(b"CFF ")
        .and_then(|cff| crate::font::cff::fd_select(cff).ok().flatten())
        .and_then(|sel| sel.get(space.to_u32() as usize).copied());
    [("space", 0x20), ("uni00A0", 0xA0)].into_iter().map(|(name, codepoint)| Blank { name, codepoint, advance, fd }).collect()
}

/// Builds the completed font in memory.
pub fn build_font(font: &SourceFont, plan: &Plan, glyphs: &[ComposedGlyph], opts: &WriteOptions) -> Result<(Vec<u8>, WriteSummary)> {
    let f = font.font_ref();
    let werr = |m: String| Error::write(&font.path, m);
    // Intermediates are composed inline: only encoded items become glyphs, in gid order.
    let composed: Vec<&ComposedGlyph> = glyphs.iter().filter(|g| g.gid.is_some()).collect();
    let n_old = font.num_glyphs as usize;
    // Glyphs of the source kept in the output: all of them, or .notdef for a companion font.
    let keep = if opts.companion { 1 } else { n_old };
    // The companion's blanks come first (glyphs 1 and 2), as empty glyphs, then the composed ones.
    let blanks = if opts.companion { companion_blanks(font) } else { Vec::new() };
    let blank_glyphs: Vec<ComposedGlyph> = (0..blanks.len()).map(|k| ComposedGlyph::standalone(GlyphId::new((keep + k) as u32), BezPath::new())).collect();
    // Shared forms come last, after the composed glyphs (whose ids the plan gave), as far as the
    // glyph ids go (the pipeline made room).
    let forms = if shares_forms(font, opts) { shared_forms(composed.iter().copied()) } else { Vec::new() };
    let first_form = keep + blank_glyphs.len() + composed.len();
    let forms = &forms[..forms.len().min((crate::plan::MAX_GLYPHS).saturating_sub(first_form))];
    let form_glyphs: Vec<ComposedGlyph> = forms.iter().enumerate().map(|(k, f)| ComposedGlyph::standalone(GlyphId::new((first_form + k) as u32), BezPath::clone(f))).collect();
    let form_gid: HashMap<*const BezPath, GlyphId> = forms.iter().zip(&form_glyphs).map(|(f, g)| (Arc::as_ptr(f), g.gid())).collect();
    let glyphs: Vec<&ComposedGlyph> = blank_glyphs.iter().chain(composed.iter().copied()).chain(&form_glyphs).collect();
    let glyphs = glyphs.as_slice();
    // Per written glyph: its name, its character and its advance.
    let names: Vec<String> = blanks
        .iter()
        .map(|b| b.name.to_string())
        .chain(composed.iter().map(|g| glyph_name(plan.items[g.item].target, g.item)))
        .chain((0..forms.len()).map(|k| format!("fc.form.{k}")))
        .collect();
    let codepoints: Vec<Option<u32>> =
        blanks.iter().map(|b| Some(b.codepoint)).chain(composed.iter().map(|g| plan.items[g.item].target.map(|c| c as u32))).chain(forms.iter().map(|_| None)).collect();
    // The composites: exact compositions of glyphs (and of shared forms), one level deep: a new
    // glyph written as a composite is replaced by its own components (fontbakery's
    // nested_components FAILs composites of composites, which some rasterisers mishandle, and
    // each level rounds its offsets once more). Parts come before the glyphs made of them.
    let mut composites: Vec<Option<Vec<(GlyphId, Affine)>>> = Vec::with_capacity(glyphs.len());
    for g in glyphs {
        // A form without a glyph of its own (not shared) leaves the glyph simple.
        // A variable font's new glyphs are simple: each master is composed where it is, and a
        // composite's component matrices cannot vary (only its offsets could).
        let parts = g.exact.as_ref().filter(|_| !(opts.flatten || opts.companion || font.design_space().is_some())).and_then(|exact| {
            let mut list = Vec::with_capacity(exact.len());
            for (d, t) in exact {
                let id = match d {
                    Drawn::Glyph(id) => *id,
                    Drawn::Form(f) => *form_gid.get(&Arc::as_ptr(f))?,
                };
                match (id.to_u32() as usize).checked_sub(keep).and_then(|k| composites.get(k)).and_then(|c| c.as_ref()) {
                    Some(inner) => list.extend(inner.iter().map(|(g2, t2)| (*g2, *t * *t2))),
                    None => list.push((id, *t)),
                }
            }
            Some(list)
        });
        composites.push(parts);
    }
    let n_new = keep + glyphs.len();
    let out_gid = |k: usize| GlyphId::new((keep + k) as u32);
    if n_new > crate::plan::MAX_GLYPHS {
        return Err(werr(format!("{n_new} glyphs exceed the 65,535-glyph limit")));
    }
    let mut summary = WriteSummary { glyphs_before: keep, glyphs_after: n_new, shared_forms: forms.len(), ..Default::default() };
    let mut builder = FontBuilder::new();
    let mut replaced: HashSet<Tag> = HashSet::new();

    // Metrics of the new glyphs follow the font's ideographs.
    let em = font.em_box();
    let advance = em.width().round().clamp(0.0, u16::MAX as f64) as u16;
    let advances: Vec<u16> = blanks.iter().map(|b| b.advance).chain(composed.iter().map(|_| advance)).chain(forms.iter().map(|_| advance)).collect();
    let vert = VerticalStyle::measure(font);

    // name, first: a renamed CFF table takes its names from it.
    let renamed = opts.rename.is_some() || opts.companion;
    let cff_names = match font.table(b"name") {
        Some(_) if renamed => {
            let (table, cff_names) = name::rewrite(&f, opts.rename.as_ref(), opts.companion, &mut summary.warnings).map_err(werr)?;
            builder.add_raw(Tag::new(b"name"), table);
            replaced.insert(Tag::new(b"name"));
            Some(cff_names)
        }
        _ => opts.rename.as_ref().map(|r| cff::CffNames { font_name: r.postscript.clone(), full_name: r.family.clone(), family_name: r.family.clone() }),
    };
    if opts.rename.is_none()
        && !opts.companion
        && let Some(w) = name::licence_warning(&f)
    {
        summary.warnings.push(w);
    }

    // Outlines (and maxp, which counts them).
    let bboxes: Vec<Rect>;
    // A variable font's gvar and HVAR (`gvar`), when its glyphs vary.
    let mut variable: Vec<(Tag, Vec<u8>)> = Vec::new();
    let mut maxp_table = font.table(b"maxp").unwrap_or_default().to_vec();
    maxp::apply_num_glyphs(&mut maxp_table, n_new as u16);
    match font.flavor {
        Flavor::TrueType => {
            let mut out = truetype::build_glyf(&f, keep as u16, glyphs, &composites).map_err(werr)?;
            variable = variations(font, &f, keep, advance, std::mem::take(&mut out.written), opts, &mut summary.warnings).map_err(werr)?;
            bboxes = out.bboxes.clone();
            summary.composites = out.composites;
            maxp::apply_glyf_maxima(&mut maxp_table, &out);
            builder.add_raw(Tag::new(b"glyf"), out.glyf);
            builder.add_raw(Tag::new(b"loca"), out.loca);
            replaced.extend([Tag::new(b"glyf"), Tag::new(b"loca")]);
        }
        Flavor::Cff => {
            let cff = cff_outlines(font, &blanks, &composed, &names, &advances, keep, cff_names.as_ref())?;
            bboxes = glyphs.iter().map(|g| round_rect(g.outline.bounding_box())).collect();
            builder.add_raw(Tag::new(b"CFF "), cff);
            replaced.insert(Tag::new(b"CFF "));
            if let Some(source) = font.table(b"VORG") {
                let base = if opts.companion { vorg::companion_base(source) } else { source.to_vec() };
                let origins: Vec<(u16, i16)> = (0..glyphs.len()).map(|k| (out_gid(k).to_u32() as u16, vert.origin_y.round() as i16)).collect();
                let v = vorg::extend_vorg(&base, &origins).map_err(|e| werr(format!("VORG: {e}")))?;
                builder.add_raw(Tag::new(b"VORG"), v);
                replaced.insert(Tag::new(b"VORG"));
            }
        }
    }
    builder.add_raw(Tag::new(b"maxp"), maxp_table);
    replaced.insert(Tag::new(b"maxp"));
    for (tag, table) in variable {
        builder.add_raw(tag, table);
        replaced.insert(tag);
    }

    // head: long loca for TrueType, union bbox, optional timestamp.
    let mut head_table = head::source(font.table(b"head").unwrap_or_default()).map_err(werr)?;
    if font.flavor == Flavor::TrueType {
        head::apply_long_loca(&mut head_table);
    }
    head::apply_bbox(&mut head_table, &bboxes);
    if let Some(secs) = opts.modified {
        head::apply_modified(&mut head_table, secs);
    }
    builder.add_raw(Tag::new(b"head"), head_table);
    replaced.insert(Tag::new(b"head"));

    // hmtx/hhea.
    let inked = |g: &ComposedGlyph| !g.outline.is_empty();
    let rows = glyphs.iter().zip(&bboxes).zip(&advances).map(|((g, b), &a)| (a, b.x0.round() as i16, inked(g).then_some(b.x1.round() as i16)));
    // A companion keeps .notdef only: its hhea figures are its own glyphs', not the source's.
    let notdef_box = opts.companion.then(|| font.outline_as_drawn(GlyphId::new(0)).ok().filter(|o| !o.elements().is_empty()).map(|o| round_rect(o.bounding_box())));
    let kept_extents = |vertical: bool| -> Option<Vec<i16>> {
        let extent = notdef_box?.map_or(0.0, |b| if vertical { vert.origin_y - b.y0 } else { b.x1 });
        Some(vec![extent.round().clamp(-32768.0, 32767.0) as i16])
    };
    let (hmtx_table, hstats) = hmtx::extend(&f, false, keep, rows, kept_extents(false).as_deref()).map_err(werr)?;
    let average_advance = os2::average_advance(&hmtx_table);
    builder.add_raw(Tag::new(b"hmtx"), hmtx_table);
    let mut hhea_table = font.table(b"hhea").unwrap_or_default().to_vec();
    hhea::apply_stats(&mut hhea_table, &hstats, n_new);
    builder.add_raw(Tag::new(b"hhea"), hhea_table);
    replaced.extend([Tag::new(b"hmtx"), Tag::new(b"hhea")]);

    // vmtx/vhea when present: top side bearing from the font's vertical origin.
    if font.table(b"vmtx").is_some() && font.table(b"vhea").is_some() {
        let vadv = vert.advance.round().clamp(0.0, u16::MAX as f64) as u16;
        let rows = glyphs.iter().zip(&bboxes).map(|(g, b)| {
            if !inked(g) {
                return (vadv, 0, None);
            }
            let tsb = (vert.origin_y - b.y1).round() as i16;
            (vadv, tsb, Some((vert.origin_y - b.y0).round() as i16))
        });
        let (vmtx_table, vstats) = hmtx::extend(&f, true, keep, rows, kept_extents(true).as_deref()).map_err(werr)?;
        builder.add_raw(Tag::new(b"vmtx"), vmtx_table);
        let mut vhea_table = font.table(b"vhea").unwrap_or_default().to_vec();
        hhea::apply_stats(&mut vhea_table, &vstats, n_new);
        builder.add_raw(Tag::new(b"vhea"), vhea_table);
        replaced.extend([Tag::new(b"vmtx"), Tag::new(b"vhea")]);
    }

    // cmap: every original mapping plus the new characters; format 14 kept.
    let mut mappings: BTreeMap<u32, GlyphId> = if opts.companion { BTreeMap::new() } else { font.cmap() };
    let mut new_cps = Vec::new();
    for (k, cp) in codepoints.iter().enumerate() {
        if let Some(c) = *cp {
            mappings.insert(c, out_gid(k));
            new_cps.push(c);
        }
    }
    builder.add_raw(Tag::new(b"cmap"), cmap::build(&f, &mappings).map_err(werr)?);
    replaced.insert(Tag::new(b"cmap"));

    // post: names for the new glyphs when the font has names.
    if let Some(source) = font.table(b"post") {
        let (p, warn) = post::extend(&f, source, keep, &names, opts.companion && font.flavor == Flavor::TrueType).map_err(werr)?;
        if let Some(w) = warn {
            summary.warnings.push(w);
        }
        builder.add_raw(Tag::new(b"post"), p);
        replaced.insert(Tag::new(b"post"));
    }

    // OS/2 Unicode ranges and char indices.
    if let Some(source) = font.table(b"OS/2") {
        let mut table = os2::extend(source, &new_cps, &mappings, average_advance);
        if opts.companion {
            os2::apply_monospaced_panose(&mut table);
        }
        builder.add_raw(Tag::new(b"OS/2"), table);
        replaced.insert(Tag::new(b"OS/2"));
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
        if let Some((_, why)) = DROPPED.iter().find(|(t, _)| Tag::new(t) == tag)
            && (!glyphs.is_empty() || tag == Tag::new(b"DSIG"))
        {
            summary.warnings.push(format!("dropped '{tag}' table ({why})"));
            continue;
        }
        if let Some(d) = f.table_data(tag) {
            builder.add_raw(tag, d.as_bytes().to_vec());
        }
    }
    Ok((builder.build(), summary))
}

/// A variable font's gvar for the output (and HVAR, when the source has one; VVAR is in
/// [`DROPPED`]) from what `build_glyf` wrote: the new glyphs' own
/// points and their advance (phantom point 2) varying as the font's ideographs' advance does
/// (`reference_ideograph`). Nothing for a static font or one whose glyphs do not vary.
fn variations(font: &SourceFont, f: &read_fonts::FontRef<'_>, keep: usize, advance: u16, written: Vec<truetype::Written>, opts: &WriteOptions, warnings: &mut Vec<String>) -> std::result::Result<Vec<(Tag, Vec<u8>)>, String> {
    use truetype::Written;
    let Some(space) = font.design_space().filter(|s| !s.regions.is_empty()).map(|s| s.for_masters(opts.peak_masters)) else { return Ok(Vec::new()) };
    let space = &space;
    let masters = space.masters();
    let reference = reference_ideograph(font, advance);
    let adv = |coords: &[read_fonts::types::F2Dot14]| reference.and_then(|r| font.advance_at(r, coords)).map_or(advance as f64, |a| a as f64);
    let (a0, am): (f64, Vec<f64>) = (adv(&[]), masters.iter().map(|m| adv(m)).collect());
    let advances: Vec<f64> = std::iter::once(advance as f64).chain(am.iter().map(|a| advance as f64 + a - a0)).collect();
    let new: Vec<Option<gvar::NewVariation>> = written
        .into_iter()
        .map(|w| {
            match w {
                Written::Static => None,
                Written::Simple(points) => Some(gvar::NewVariation { points, advances: advances.clone() }),
            }
        })
        .collect();
    let added = new.len();
    let mut tables = vec![(Tag::new(b"gvar"), gvar::build_gvar(f, keep, space, &new)?)];
    if font.table(b"HVAR").is_some() {
        let r = reference.ok_or("'HVAR': no ideograph to take the new glyphs' advance variation from")?;
        let (hvar, note) = gvar::extend_hvar(f, keep, added, r)?;
        tables.push((Tag::new(b"HVAR"), hvar));
        warnings.extend(note);
    }
    Ok(tables)
}

/// The ideograph whose advance variation new glyphs take: the first URO ideograph whose default
/// advance is the new glyphs' (`advance`), else the first URO ideograph.
fn reference_ideograph(font: &SourceFont, advance: u16) -> Option<GlyphId> {
    let cmap = font.cmap();
    let uro = || cmap.range(0x4E00..=0x9FFF).map(|(_, g)| *g);
    uro().find(|&g| font.advance(g).is_some_and(|a| a.round() as i64 == advance as i64)).or_else(|| uro().next())
}

/// Extends the CFF table with the new glyphs (always flattened: CFF has no composites). A CID-keyed
/// glyph takes the FD of its main part, the one covering the largest area once placed.
///
/// `names` and `advances` are per written glyph: the `blanks` first, then the `composed` glyphs.
fn cff_outlines(
    font: &SourceFont,
    blanks: &[Blank],
    composed: &[&ComposedGlyph],
    names: &[String],
    advances: &[u16],
    keep: usize,
    renamed: Option<&cff::CffNames>,
) -> Result<Vec<u8>> {
    let bad = |e: crate::font::cff::CffReadError| Error::bad_font(&font.path, format!("CFF: {e}"));
    let cff = font.table(b"CFF ").ok_or_else(|| Error::bad_font(&font.path, "missing 'CFF ' table"))?;
    let fd_select = crate::font::cff::fd_select(cff).map_err(bad)?;
    let n_old = font.num_glyphs as usize;
    // FDs of the composed glyphs, indexed by rank (a part that is a new glyph has gid n_old + rank).
    let mut fds: Vec<Option<u16>> = Vec::with_capacity(composed.len());
    for g in composed {
        let main = g.components.iter().max_by(|a, b| a.1.determinant().abs().total_cmp(&b.1.determinant().abs())).map(|c| c.0.to_u32() as usize);
        let fd = match (&fd_select, main) {
            (Some(sel), Some(gid)) if gid < n_old => sel.get(gid).copied(),
            (Some(_), Some(gid)) => fds.get(gid - n_old).copied().flatten(),
            _ => None,
        };
        fds.push(fd);
    }
    let empty = kurbo::BezPath::new();
    let outlines = blanks.iter().map(|_| cff::CffOutline::Path(&empty)).chain(composed.iter().map(|g| cff::CffOutline::Stored(&g.outline)));
    let all_fds = blanks.iter().map(|b| b.fd).chain(fds);
    let new: Vec<cff::NewCffGlyph<'_>> = outlines
        .zip(names)
        .zip(advances)
        .zip(all_fds)
        .map(|(((outline, name), &advance), fd)| cff::NewCffGlyph { name, outline, advance, fd })
        .collect();
    let out = if keep < n_old {
        // A companion font: glyph 0 drawn again from its outline, so that the source's
        // subroutines can go (`cff::companion`).
        let notdef = font.outline(GlyphId::NOTDEF)?;
        let advance = font.advance(GlyphId::NOTDEF).unwrap_or(0.0).round().clamp(0.0, u16::MAX as f32) as u16;
        let glyph0 = cff::NewCffGlyph { name: ".notdef", outline: (&notdef).into(), advance, fd: None };
        cff::companion(cff, &glyph0, &new, renamed)
    } else {
        cff::extend(cff, &new, renamed)
    };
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
                if let Ok(o) = font.outline_as_drawn(*gid)
                    && !o.elements().is_empty()
                {
                    origin.push(o.bounding_box().y1 + tsb as f64);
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

/// Writes `bytes` to `out` through a temporary file in the same directory and a rename, so that
/// a failure leaves no partial output; refuses to overwrite `input`.
pub fn write_atomically(input: &Path, out: &Path, bytes: &[u8]) -> Result<()> {
    let mut staged = Staged::new(input);
    staged.add(out, bytes)?;
    staged.commit()
}

/// Output files that appear together or not at all (a completed font, its companion, the proof
/// pages, the report): each is written to a temporary file beside it as soon as it is made (so
/// that its bytes need not be held while the next is built), and [`Staged::commit`] renames
/// them all into place. Dropped without a commit (an error on the way), the temporary files go.
pub struct Staged {
    input: Option<PathBuf>,
    /// (output, its temporary file), in the order added.
    files: Vec<(PathBuf, PathBuf)>,
    /// The outputs' canonical paths: one path is not written twice.
    seen: Vec<PathBuf>,
}

/// A path's canonical form; for a file that does not exist yet, its directory's and its name.
fn canonical(p: &Path) -> Option<PathBuf> {
    std::fs::canonicalize(p).ok().or_else(|| {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        Some(std::fs::canonicalize(dir).ok()?.join(p.file_name()?))
    })
}

impl Staged {
    /// Outputs of a run on `input`, which is never overwritten.
    pub fn new(input: &Path) -> Staged {
        Staged { input: canonical(input), files: Vec::new(), seen: Vec::new() }
    }

    /// Writes `bytes` to a temporary file for `out`.
    pub fn add(&mut self, out: &Path, bytes: &[u8]) -> Result<()> {
        if let Some(c) = canonical(out) {
            if Some(&c) == self.input.as_ref() {
                return Err(Error::Usage(format!("{}: refusing to overwrite the input font", out.display())));
            }
            if self.seen.contains(&c) {
                return Err(Error::Usage(format!("{}: given as two outputs (font, companion, proof or report)", out.display())));
            }
            self.seen.push(c);
        }
        let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
        let name = out.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
        let tmp = dir.join(format!(".{name}.fontcomplete-{}-{}.tmp", std::process::id(), self.files.len()));
        let r = (|| {
            let mut file = std::fs::File::create(&tmp)?;
            file.write_all(bytes)?;
            file.sync_all()
        })();
        if let Err(source) = r {
            let _ = std::fs::remove_file(&tmp);
            return Err(Error::Io { path: out.to_path_buf(), source });
        }
        self.files.push((out.to_path_buf(), tmp));
        Ok(())
    }

    /// Renames every file into place. Should one rename fail (a directory in the way of the name,
    /// say), the outputs renamed before it are removed too: no output is better than some.
    pub fn commit(mut self) -> Result<()> {
        let files = std::mem::take(&mut self.files);
        for (k, (out, tmp)) in files.iter().enumerate() {
            if let Err(source) = std::fs::rename(tmp, out) {
                for (_, t) in &files[k..] {
                    let _ = std::fs::remove_file(t);
                }
                for (done, _) in &files[..k] {
                    let _ = std::fs::remove_file(done);
                }
                return Err(Error::Io { path: out.clone(), source });
            }
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        for (_, tmp) in &self.files {
            let _ = std::fs::remove_file(tmp);
        }
    }
}
