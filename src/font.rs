//! Reading the source font: file → one face (TTC member), its cmap, outlines and metrics.
//!
//! Everything here is read-only: the input file is loaded into memory once and never written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use kurbo::{BezPath, Rect, Shape};
use read_fonts::{FontRef, TableProvider, types::Tag};
use skrifa::{
    GlyphId, MetadataProvider,
    instance::{LocationRef, Size},
    outline::{DrawSettings, OutlinePen},
};

use crate::error::{Error, Result};

/// The CFF table reader. It lives here, not under `write`, because reading comes first: opening a
/// font parses its CFF table (`check_structure`), and `write::cff` lays out the same parsed
/// structure again with new glyphs. `write` builds on `font`, never the other way round.
pub mod cff;

/// A variable font's axes and regions (`fvar`, `gvar`).
pub mod design;

/// The outline format of the source face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Flavor {
    /// `glyf`/`loca` quadratic outlines.
    TrueType,
    /// `CFF ` cubic outlines (name-keyed or CID-keyed).
    Cff,
}

/// One face of a font file, owned in memory.
pub struct SourceFont {
    pub path: PathBuf,
    pub index: u32,
    data: Vec<u8>,
    pub flavor: Flavor,
    pub upem: u16,
    pub num_glyphs: u16,
    /// [`SourceFont::em_box`], measured on first use: it draws a sample of the ideographs, and
    /// every stage needs it.
    em: std::sync::OnceLock<Rect>,
    /// [`SourceFont::slant`]: the shear [`SourceFont::outline`] takes out.
    slant: f64,
    /// A variable font's axes and the regions its glyphs vary over; `None` for a static font.
    design: Option<design::DesignSpace>,
    /// Where in a variable font's design space every outline and advance is drawn (normalised
    /// coordinates; empty: the default). A view at a master (`SourceFont::at_location`) is
    /// composed like a static font.
    location: Vec<read_fonts::types::F2Dot14>,
}

impl std::fmt::Debug for SourceFont {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SourceFont")
            .field("path", &self.path)
            .field("index", &self.index)
            .field("flavor", &self.flavor)
            .field("num_glyphs", &self.num_glyphs)
            .finish()
    }
}

impl SourceFont {
    /// Reads `path` and selects face `index` (0 for a plain font file).
    pub fn open(path: impl AsRef<Path>, index: u32) -> Result<SourceFont> {
        let path = path.as_ref().to_path_buf();
        let data = std::fs::read(&path).map_err(|source| Error::Io { path: path.clone(), source })?;
        SourceFont::from_bytes(path, data, index)
    }

    /// Parses an in-memory font; `path` is only used in messages.
    pub fn from_bytes(path: PathBuf, data: Vec<u8>, index: u32) -> Result<SourceFont> {
        if data.is_empty() {
            return Err(Error::bad_font(&path, "empty file"));
        }
        let font = match FontRef::from_index(&data, index) {
            Ok(f) => f,
            Err(read_fonts::ReadError::InvalidCollectionIndex(i)) => {
                let n = read_fonts::CollectionRef::new(&data).map(|c| c.len()).unwrap_or(1);
                return Err(Error::Usage(format!(
                    "{}: face index {i} out of range (the file has {n} face{})",
                    path.display(),
                    if n == 1 { "" } else { "s" }
                )));
            }
            Err(e) => return Err(Error::bad_font(&path, format!("not a font file ({e})"))),
        };
        // A record past the end of the file would make its table silently "missing".
        for rec in font.table_directory().table_records() {
            let (off, len) = (rec.offset() as u64, rec.length() as u64);
            if off + len > data.len() as u64 {
                return Err(Error::bad_font(
                    &path,
                    format!("'{}' table (offset {off}, length {len}) extends past the end of the file ({} bytes)", rec.tag(), data.len()),
                ));
            }
        }
        for tag in [b"head", b"maxp", b"cmap", b"hhea", b"hmtx"] {
            if font.table_data(Tag::new(tag)).is_none() {
                return Err(Error::bad_font(
                    &path,
                    format!("missing required '{}' table", String::from_utf8_lossy(tag)),
                ));
            }
        }
        let flavor = if font.table_data(Tag::new(b"CFF2")).is_some() {
            let what = if font.table_data(Tag::new(b"fvar")).is_some() { "CFF2 variable fonts are not supported (glyf + gvar variable fonts are)" } else { "CFF2 outlines are not supported" };
            return Err(Error::unsupported(&path, what));
        } else if font.table_data(Tag::new(b"glyf")).is_some() {
            if font.table_data(Tag::new(b"loca")).is_none() {
                return Err(Error::bad_font(&path, "'glyf' table without 'loca'"));
            }
            Flavor::TrueType
        } else if font.table_data(Tag::new(b"CFF ")).is_some() {
            Flavor::Cff
        } else {
            return Err(Error::bad_font(&path, "no outlines: neither 'glyf' nor 'CFF ' table"));
        };
        let head = font.head().map_err(|e| Error::bad_font(&path, format!("bad 'head' table: {e}")))?;
        let upem = head.units_per_em();
        if !(16..=16384).contains(&upem) {
            return Err(Error::bad_font(&path, format!("unitsPerEm {upem} outside 16..16384")));
        }
        let maxp = font.maxp().map_err(|e| Error::bad_font(&path, format!("bad 'maxp' table: {e}")))?;
        let num_glyphs = maxp.num_glyphs();
        if num_glyphs == 0 {
            return Err(Error::bad_font(&path, "maxp.numGlyphs is 0"));
        }
        font.hhea().map_err(|e| Error::bad_font(&path, format!("bad 'hhea' table: {e}")))?;
        font.cmap().map_err(|e| Error::bad_font(&path, format!("bad 'cmap' table: {e}")))?;
        check_structure(&font, flavor, num_glyphs).map_err(|m| Error::bad_font(&path, m))?;
        if flavor == Flavor::Cff && font.table_data(Tag::new(b"fvar")).is_some() {
            return Err(Error::unsupported(&path, "a 'CFF ' font with 'fvar' is not a valid variable font (CFF outlines do not vary)"));
        }
        let design = design::DesignSpace::read(&font, num_glyphs).map_err(|m| Error::bad_font(&path, m))?;
        let slant = design_slant(&font);
        let source = SourceFont { path, index, data, flavor, upem, num_glyphs, em: std::sync::OnceLock::new(), slant, design, location: Vec::new() };
        if source.cmap().is_empty() {
            return Err(Error::bad_font(&source.path, "the cmap maps no character to a glyph of the font"));
        }
        source.check_outlines()?;
        Ok(source)
    }

    /// Every glyph must draw: the output keeps the original glyphs byte for byte, so a broken one
    /// (bad point counts, a composite cycle or fan-out bomb, a component past numGlyphs) would
    /// make the completed font invalid.
    fn check_outlines(&self) -> Result<()> {
        use rayon::prelude::*;
        let font = self.font_ref();
        let outlines = font.outline_glyphs();
        let glyf = match self.flavor {
            Flavor::TrueType => Some((font.loca(None), font.glyf())),
            Flavor::Cff => None,
        };
        (0..self.num_glyphs as u32).into_par_iter().try_for_each(|g| {
            let gid = GlyphId::new(g);
            let bad = |m: &str| Error::bad_font(&self.path, format!("glyph {g}: {m}"));
            // read-fonts reads a simple glyph's arrays lazily: a contour count larger than the data
            // gives a short array (and an empty outline) instead of an error.
            if let Some((Ok(loca), Ok(glyf))) = &glyf
                && let Ok(Some(read_fonts::tables::glyf::Glyph::Simple(s))) = loca.get_glyf(gid, glyf) {
                    let ends = s.end_pts_of_contours();
                    if ends.len() != s.number_of_contours().max(0) as usize || ends.windows(2).any(|w| w[1].get() <= w[0].get()) {
                        return Err(bad(&format!("{} contours declared, end points truncated or not increasing", s.number_of_contours())));
                    }
                }
            let glyph = outlines.get(gid).ok_or_else(|| bad("outline data cannot be read (malformed glyph, composite cycle or component out of range)"))?;
            glyph
                .draw(DrawSettings::unhinted(Size::unscaled(), LocationRef::default()), &mut NullPen)
                .map(|_| ())
                .map_err(|e| bad(&e.to_string()))
        })
    }

    /// A read-fonts view of the face. Cheap: re-parses only the table directory.
    pub fn font_ref(&self) -> FontRef<'_> {
        // `from_bytes` succeeded with the same data and index, so this cannot fail.
        FontRef::from_index(&self.data, self.index).expect("validated in SourceFont::from_bytes")
    }

    /// Raw bytes of one table of the face.
    pub fn table(&self, tag: &[u8; 4]) -> Option<&[u8]> {
        self.font_ref().table_data(Tag::new(tag)).map(|d| d.as_bytes())
    }

    /// Code point → glyph for every mapping of the best Unicode cmap subtable.
    pub fn cmap(&self) -> BTreeMap<u32, GlyphId> {
        self.font_ref().charmap().mappings().filter(|(_, g)| g.to_u32() < self.num_glyphs as u32).collect()
    }

    /// The glyph outline in font units (y up), unhinted, **upright**: an oblique design's slant
    /// ([`SourceFont::slant`]) taken out (`x −= slant · y`), so that every stage — harvest,
    /// statistics, CAR's images, composition, checks, eval — places parts on an upright grid.
    /// Moving or scaling a part of an oblique design as drawn moves it off the slant (a part
    /// raised to the top of ⿱ must also move right; squeezed to half the height, its strokes
    /// would lean twice as much). Composition puts the slant back ([`crate::compose::to_font_frame`]).
    /// Errors name the glyph.
    pub fn outline(&self, gid: GlyphId) -> Result<BezPath> {
        self.outline_at(gid, &self.location)
    }

    /// [`SourceFont::outline`] at normalised coordinates `coords` (one per `fvar` axis) of a
    /// variable font, upright like it.
    pub fn outline_at(&self, gid: GlyphId, coords: &[read_fonts::types::F2Dot14]) -> Result<BezPath> {
        let mut p = self.drawn_at(gid, coords)?;
        if self.slant != 0.0 {
            p.apply_affine(kurbo::Affine::new([1.0, 0.0, -self.slant, 1.0, 0.0, 0.0]));
        }
        Ok(p)
    }

    /// The glyph as the font draws it at normalised `coords` (slant included). Errors name the glyph.
    fn drawn_at(&self, gid: GlyphId, coords: &[read_fonts::types::F2Dot14]) -> Result<BezPath> {
        let font = self.font_ref();
        let outlines = font.outline_glyphs();
        let glyph = outlines
            .get(gid)
            .ok_or_else(|| Error::bad_font(&self.path, format!("glyph {} has no outline data", gid.to_u32())))?;
        let mut pen = BezPen(BezPath::new());
        glyph
            .draw(DrawSettings::unhinted(Size::unscaled(), LocationRef::new(coords)), &mut pen)
            .map_err(|e| Error::bad_font(&self.path, format!("glyph {}: {e}", gid.to_u32())))?;
        Ok(pen.0)
    }

    /// The font as drawn at normalised `coords`, as if instanced there: every outline, advance
    /// and the em box at that location, and no design space of its own (a static view).
    pub fn at_location(&self, coords: &[read_fonts::types::F2Dot14]) -> SourceFont {
        SourceFont {
            path: self.path.clone(),
            index: self.index,
            data: self.data.clone(),
            flavor: self.flavor,
            upem: self.upem,
            num_glyphs: self.num_glyphs,
            em: std::sync::OnceLock::new(),
            slant: self.slant,
            design: None,
            location: coords.to_vec(),
        }
    }

    /// A variable font's design space (`fvar` axes, the regions of `gvar`); `None` when static.
    pub fn design_space(&self) -> Option<&design::DesignSpace> {
        self.design.as_ref()
    }

    /// Horizontal advance of a glyph at normalised coordinates (HVAR or gvar's phantom points).
    pub fn advance_at(&self, gid: GlyphId, coords: &[read_fonts::types::F2Dot14]) -> Option<f32> {
        self.font_ref().glyph_metrics(Size::unscaled(), LocationRef::new(coords)).advance_width(gid)
    }

    /// The slant of an oblique or italic design, as the shear `x += slant · y` its upright
    /// strokes have: `tan(−post.italicAngle)` (Smiley Sans, −8°: 0.14); 0 for an upright font.
    pub fn slant(&self) -> f64 {
        self.slant
    }

    /// The glyph outline as the font draws it (slant included). Errors name the glyph.
    pub fn outline_as_drawn(&self, gid: GlyphId) -> Result<BezPath> {
        self.drawn_at(gid, &self.location)
    }

    /// Horizontal advance of a glyph in font units.
    pub fn advance(&self, gid: GlyphId) -> Option<f32> {
        self.advance_at(gid, &self.location)
    }

    /// The box in which the font's ideographs are designed, in font units (y up; upright, as
    /// [`SourceFont::outline`] draws).
    ///
    /// Width: the median advance of URO ideographs. Height: the em (unitsPerEm), or the median ink
    /// height of those ideographs if that is taller; centred on their median ink centre, so that
    /// fonts whose ascender/descender do not describe the ideographic em box (most Kai and display
    /// fonts) still get the right box. Condensed fonts (Smiley Sans: advance 800, ink 969 high)
    /// get a box narrower than it is tall: a square of the advance would clip their glyphs.
    pub fn em_box(&self) -> Rect {
        *self.em.get_or_init(|| self.measure_em_box())
    }

    fn measure_em_box(&self) -> Rect {
        let cmap = self.cmap();
        let metrics = self.font_ref().glyph_metrics(Size::unscaled(), LocationRef::new(&self.location));
        let mut advances = Vec::new();
        let mut centres = Vec::new();
        let mut heights = Vec::new();
        // A sample is enough for a median; take every 7th ideograph to keep this cheap.
        for (i, (_, gid)) in cmap.range(0x4E00..=0x9FFF).enumerate() {
            if i % 7 != 0 {
                continue;
            }
            if let Some(a) = metrics.advance_width(*gid) {
                advances.push(a as f64);
            }
            if let Ok(p) = self.outline(*gid)
                && !p.elements().is_empty() {
                    let b = p.bounding_box();
                    centres.push((b.y0 + b.y1) / 2.0);
                    heights.push(b.height());
                }
        }
        let width = median(&mut advances).unwrap_or(self.upem as f64);
        let centre = median(&mut centres).unwrap_or_else(|| {
            // No ideographs: fall back to the OS/2 typographic box, else 88/12 of the em.
            self.font_ref()
                .os2()
                .ok()
                .map(|os2| (os2.s_typo_ascender() as f64 + os2.s_typo_descender() as f64) / 2.0)
                .unwrap_or(self.upem as f64 * 0.38)
        });
        let height = (self.upem as f64).max(median(&mut heights).unwrap_or(0.0) * 1.02);
        Rect::new(0.0, centre - height / 2.0, width, centre + height / 2.0)
    }
}

/// Structural checks that the rest of the pipeline relies on, as ots-sanitize makes them: loca
/// and hmtx/vmtx cover numGlyphs, CFF has numGlyphs charstrings, the Unicode cmap subtables parse.
fn check_structure(font: &FontRef<'_>, flavor: Flavor, num_glyphs: u16) -> std::result::Result<(), String> {
    let n = num_glyphs as usize;
    // The tables the writer patches in place must be well formed (ots-sanitize's header checks).
    let raw = |tag: &[u8; 4]| font.table_data(Tag::new(tag)).map(|d| d.as_bytes());
    let be32 = |d: &[u8], o: usize| d.get(o..o + 4).map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
    let head = raw(b"head").unwrap_or_default();
    let i16_at = |o: usize| head.get(o..o + 2).map_or(0, |b| i16::from_be_bytes([b[0], b[1]]));
    if be32(head, 0).map(|v| v >> 16) != Some(1) || be32(head, 12) != Some(0x5F0F_3CF5) || i16_at(52) != 0 {
        return Err("bad 'head' table: version, magic number or glyphDataFormat".into());
    }
    if i16_at(36) > i16_at(40) || i16_at(38) > i16_at(42) {
        return Err("bad 'head' table: xMin > xMax or yMin > yMax".into());
    }
    let maxp = raw(b"maxp").unwrap_or_default();
    match (flavor, be32(maxp, 0)) {
        (Flavor::TrueType, Some(0x0001_0000)) if maxp.len() >= 32 => {}
        (Flavor::Cff, Some(0x0000_5000 | 0x0001_0000)) => {}
        (_, v) => return Err(format!("bad 'maxp' table: version {:#010x} with {} bytes", v.unwrap_or(0), maxp.len())),
    }
    for (tag, versions) in [(b"hhea", &[0x0001_0000u32][..]), (b"vhea", &[0x0001_0000, 0x0001_1000][..])] {
        if let Some(d) = raw(tag)
            && (d.len() < 36 || !be32(d, 0).is_some_and(|v| versions.contains(&v))) {
                return Err(format!("bad '{}' table: version or length", Tag::new(tag)));
            }
    }
    match flavor {
        Flavor::TrueType => {
            let fmt = font.head().map_err(|e| e.to_string())?.index_to_loc_format();
            if !(0..=1).contains(&fmt) {
                return Err(format!("head.indexToLocFormat {fmt} is neither 0 nor 1"));
            }
            let glyf_len = font.table_data(Tag::new(b"glyf")).map_or(0, |d| d.len());
            let loca = font.loca(None).map_err(|e| format!("bad 'loca' table: {e}"))?;
            let mut prev = 0;
            for i in 0..=n {
                let o = loca.get_raw(i).ok_or_else(|| format!("'loca' has fewer than {} entries (numGlyphs {n} + 1)", n + 1))? as usize;
                if o < prev || o > glyf_len {
                    return Err(format!("'loca' offset {o} of glyph {i} is out of order or past the end of 'glyf' ({glyf_len} bytes)"));
                }
                prev = o;
            }
        }
        Flavor::Cff => {
            let cff = font.table_data(Tag::new(b"CFF ")).map_or(&[][..], |d| d.as_bytes());
            let count = self::cff::num_glyphs(cff).map_err(|e| e.to_string())?;
            if count != num_glyphs {
                return Err(format!("'CFF ' has {count} charstrings, maxp.numGlyphs is {n}"));
            }
        }
    }
    for (hea, mtx) in [(b"hhea", b"hmtx"), (b"vhea", b"vmtx")] {
        let (Some(h), Some(m)) = (font.table_data(Tag::new(hea)), font.table_data(Tag::new(mtx))) else { continue };
        let (hea, mtx) = (Tag::new(hea), Tag::new(mtx));
        let long = h.as_bytes().get(34..36).map(|b| u16::from_be_bytes([b[0], b[1]]) as usize).ok_or_else(|| format!("'{hea}' table too short"))?;
        if long == 0 || long > n {
            return Err(format!("'{hea}' has {long} long metrics, expected 1..={n} (numGlyphs)"));
        }
        let need = 4 * long + 2 * (n - long);
        if m.len() < need {
            return Err(format!("'{mtx}' is {} bytes, {need} needed for {n} glyphs with {long} long metrics", m.len()));
        }
    }
    // Layout tables are copied as they are: their headers and lookup lists must at least parse
    // (ots-sanitize rejects the whole font otherwise).
    let layout = |tag: &str, r: std::result::Result<(), read_fonts::ReadError>| r.map_err(|e| format!("bad '{tag}' table: {e}"));
    if font.table_data(Tag::new(b"GPOS")).is_some() {
        let t = font.gpos().map_err(|e| format!("bad 'GPOS' table: {e}"))?;
        layout("GPOS", t.script_list().map(|_| ()).and(t.feature_list().map(|_| ())).and(t.lookup_list().and_then(|l| l.lookups().iter().try_for_each(|x| x.map(|_| ())))))?;
    }
    if font.table_data(Tag::new(b"GSUB")).is_some() {
        let t = font.gsub().map_err(|e| format!("bad 'GSUB' table: {e}"))?;
        layout("GSUB", t.script_list().map(|_| ()).and(t.feature_list().map(|_| ())).and(t.lookup_list().and_then(|l| l.lookups().iter().try_for_each(|x| x.map(|_| ())))))?;
    }
    let cmap = font.cmap().map_err(|e| format!("bad 'cmap' table: {e}"))?;
    for rec in cmap.encoding_records() {
        let (p, e) = (rec.platform_id() as u16, rec.encoding_id());
        if !(p == 0 || (p == 3 && matches!(e, 1 | 10))) {
            continue; // not a Unicode subtable: never read
        }
        match rec.subtable(cmap.offset_data()) {
            Err(err) => return Err(format!("bad 'cmap' subtable (platform {p}, encoding {e}): {err}")),
            Ok(read_fonts::tables::cmap::CmapSubtable::Format4(t)) if t.seg_count_x2() == 0 || t.seg_count_x2() % 2 != 0 => {
                return Err(format!("bad 'cmap' subtable (platform {p}, encoding {e}): format 4 segCountX2 {}", t.seg_count_x2()));
            }
            Ok(_) => {}
        }
    }
    Ok(())
}

/// A pen that only lets the outline be walked (validation).
struct NullPen;

impl OutlinePen for NullPen {
    fn move_to(&mut self, _: f32, _: f32) {}
    fn line_to(&mut self, _: f32, _: f32) {}
    fn quad_to(&mut self, _: f32, _: f32, _: f32, _: f32) {}
    fn curve_to(&mut self, _: f32, _: f32, _: f32, _: f32, _: f32, _: f32) {}
    fn close(&mut self) {}
}

pub fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    Some(v[v.len() / 2])
}

/// Collects skrifa's drawing commands into a kurbo path, keeping quadratic and cubic segments as
/// they are (TrueType stays quadratic, CFF stays cubic).
struct BezPen(BezPath);

impl OutlinePen for BezPen {
    fn move_to(&mut self, x: f32, y: f32) {
        self.0.move_to((x as f64, y as f64));
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.0.line_to((x as f64, y as f64));
    }
    fn quad_to(&mut self, cx0: f32, cy0: f32, x: f32, y: f32) {
        self.0.quad_to((cx0 as f64, cy0 as f64), (x as f64, y as f64));
    }
    fn curve_to(&mut self, cx0: f32, cy0: f32, cx1: f32, cy1: f32, x: f32, y: f32) {
        self.0.curve_to((cx0 as f64, cy0 as f64), (cx1 as f64, cy1 as f64), (x as f64, y as f64));
    }
    fn close(&mut self) {
        self.0.close_path();
    }
}

/// `tan(−post.italicAngle)`, 0 for angles under half a degree (rounding) or beyond 45° (nonsense),
/// and for a font without a readable `post`.
fn design_slant(font: &FontRef<'_>) -> f64 {
    let angle = font.post().map(|p| p.italic_angle().to_f64()).unwrap_or(0.0);
    if !angle.is_finite() || angle.abs() < 0.5 || angle.abs() > 45.0 { 0.0 } else { (-angle).to_radians().tan() }
}
