//! Proof sheets (`--proof DIR`): the new glyphs as the completed font draws them, for review in a
//! pull request. Makes PNG pages and an `index.html` that shows them with the characters listed
//! ([`render_proof`]; `crate::job` writes them with the run's other files).
//!
//! * `context-*.png`: one row per sampled character: its parts, the new glyph, and up to three
//!   characters the font already had with the same layout and a part in common, so the new glyph
//!   can be judged against the designer's own.
//! * `glyphs-*.png`: grids of new glyphs (a deterministic, evenly spaced sample over the plan).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use kurbo::Rect;
use skrifa::GlyphId;

use crate::compose::ComposedGlyph;
use crate::error::Result;
use crate::font::SourceFont;
use crate::plan::{Composition, Plan, Source};
use crate::raster;
use sheet::{GreySheet as Sheet, html_escape};

pub(crate) mod sheet;

/// Cell size in pixels.
const CELL: usize = 64;
const GRID_COLS: usize = 20;
const GRID_ROWS: usize = 10;

/// A square around the em box (condensed fonts keep their proportions), slightly larger so that
/// overshoots stay visible.
fn square_box(em: Rect) -> Rect {
    let side = em.width().max(em.height()) * 1.08;
    let c = em.center();
    Rect::new(c.x - side / 2.0, c.y - side / 2.0, c.x + side / 2.0, c.y + side / 2.0)
}

fn cell(font: &SourceFont, gid: GlyphId, em: Rect) -> Vec<f32> {
    font.outline_as_drawn(gid).map(|p| raster::rasterize_em(&p, square_box(em), CELL)).unwrap_or_else(|_| vec![0.0; CELL * CELL])
}

/// Proof pages in memory: file names (in the proof's directory) and contents.
pub type ProofPages = Vec<(String, Vec<u8>)>;

/// The proof pages of a completed font, in memory: file names (in `dir`, which only names them
/// in errors) and contents, `index.html` last. `out_font` is the written font (its own glyphs are
/// drawn, not the composer's in-memory outlines), `comps` the compositions the source font had.
pub fn render_proof(dir: &Path, out_font: &SourceFont, plan: &Plan, glyphs: &[ComposedGlyph], comps: &[Composition], placer: &str) -> Result<ProofPages> {
    let mut files: ProofPages = Vec::new();
    let mut save = |sheet: &Sheet, name: &str| -> Result<()> {
        files.push((name.to_string(), sheet.png(&dir.join(name))?));
        Ok(())
    };
    let em = out_font.em_box();
    let encoded: Vec<&ComposedGlyph> = glyphs.iter().filter(|g| g.gid.is_some()).collect();
    let cmap = out_font.cmap();
    // Existing characters by (layout, part) for the context rows.
    let mut by_part: HashMap<(crate::layout::Layout, char), Vec<char>> = HashMap::new();
    for c in comps {
        for (p, _) in &c.parts {
            let v = by_part.entry((c.layout, *p)).or_default();
            if v.len() < 3 {
                v.push(c.ch);
            }
        }
    }
    let mut html = String::new();
    let _ = write!(
        html,
        "<!doctype html><meta charset=utf-8><title>fontcomplete proof</title><style>body{{font-family:sans-serif;margin:2em}} img{{image-rendering:pixelated;border:1px solid #ccc}} .chars{{font-size:20px;letter-spacing:.3em;word-break:break-all}}</style>\
         <h1>fontcomplete proof: {} new characters</h1><p>Font: {} · placer: <b>{}</b> · glyphs drawn from the completed font at {}&nbsp;px per em.</p>",
        encoded.len(),
        html_escape(&out_font.path.display().to_string()),
        html_escape(placer),
        CELL
    );
    let summary = plan.summary();
    html.push_str("<table border=1 cellpadding=4><tr><th>layout</th><th>items</th></tr>");
    for (k, v) in &summary.per_layout {
        let _ = write!(html, "<tr><td>{k}</td><td>{v}</td></tr>");
    }
    html.push_str("</table>");

    // The self-check's flagged glyphs first, worst score first: what a reviewer must look at.
    let mut flagged: Vec<(&ComposedGlyph, crate::check::Check)> = encoded.iter().filter_map(|g| g.check.filter(|k| k.flagged()).map(|k| (*g, k))).collect();
    flagged.sort_by(|a, b| a.1.score.total_cmp(&b.1.score).then(a.0.item.cmp(&b.0.item)));
    let checked = encoded.iter().filter(|g| g.check.is_some()).count();
    if checked > 0 {
        let shown = flagged.len().min(GRID_COLS * GRID_ROWS);
        let _ = write!(
            html,
            "<h2>Flagged by the self-check</h2><p>{} of {checked} new glyphs score below {} (the worst {shown} shown, worst first): look at these before shipping; <code>--min-score</code> leaves such glyphs out.</p>",
            flagged.len(),
            crate::check::FLAG_BELOW
        );
        if shown > 0 {
            let mut sheet = Sheet::new(GRID_COLS, shown.div_ceil(GRID_COLS), CELL);
            let mut listing = String::new();
            for (k, (g, c)) in flagged.iter().take(shown).enumerate() {
                sheet.put(k % GRID_COLS, k / GRID_COLS, &cell(out_font, g.gid(), em));
                sheet.frame(k % GRID_COLS, k / GRID_COLS);
                let item = &plan.items[g.item];
                let target = item.target.map(|c| c.to_string()).unwrap_or_default();
                let _ = writeln!(listing, "<li><b>{target}</b> {} score {:.2}: {}</li>", html_escape(&item.sequence), c.score, html_escape(&c.reasons().join("; ")));
            }
            save(&sheet, "flagged-1.png")?;
            let _ = write!(html, "<img src=flagged-1.png><ol>{listing}</ol>");
        }
    }

    // Context rows: a sample spread over the plan.
    let rows = 24.min(encoded.len());
    if rows > 0 {
        let mut sheet = Sheet::new(8, rows, CELL);
        let mut listing = String::new();
        for r in 0..rows {
            let g = encoded[r * encoded.len() / rows];
            let item = &plan.items[g.item];
            let mut col = 0;
            for p in &item.parts {
                match p.source {
                    Source::Existing(gid) => sheet.put(col, r, &cell(out_font, gid, em)),
                    // `compose` returns one glyph per plan item, in order.
                    Source::Planned(j) => match glyphs.get(j) {
                        Some(x) if x.gid.is_some() => sheet.put(col, r, &cell(out_font, x.gid(), em)),
                        Some(x) => sheet.put(col, r, &raster::rasterize_em(&x.outline.to_path(), square_box(em), CELL)),
                        None => {}
                    },
                    Source::Cut(c) => {
                        if let Some(k) = plan.cut_part(c) {
                            sheet.put(col, r, &raster::rasterize_em(&k.outline, square_box(em), CELL));
                        }
                    }
                }
                sheet.frame(col, r);
                col += 1;
            }
            col = 4;
            sheet.put(col, r, &cell(out_font, g.gid(), em));
            sheet.frame(col, r);
            let mut peers = String::new();
            let related = item.parts.iter().filter_map(|p| p.ch).flat_map(|ch| by_part.get(&(item.layout, ch)).cloned().unwrap_or_default()).take(3);
            for (k, c) in related.enumerate() {
                if let Some(gid) = cmap.get(&(c as u32)) {
                    sheet.put(5 + k, r, &cell(out_font, *gid, em));
                    peers.push(c);
                }
            }
            let target = item.target.map(|c| c.to_string()).unwrap_or_default();
            let _ = writeln!(listing, "<li>{} <b>{}</b> U+{:04X} {} = {} · font's own: {}</li>", r + 1, target, item.target.map_or(0, |c| c as u32), item.layout.code(), html_escape(&item.sequence), peers);
        }
        save(&sheet, "context-1.png")?;
        let _ = write!(html, "<h2>In context</h2><p>Each row: parts (columns 1–3), the new glyph (column 5), characters the font already had with the same layout and a part in common (columns 6–8).</p><img src=context-1.png><ol>{listing}</ol>");
    }

    // Grids.
    let per_page = GRID_COLS * GRID_ROWS;
    let pages = encoded.len().div_ceil(per_page).min(5);
    let sample = (pages * per_page).min(encoded.len());
    for page in 0..pages {
        let mut sheet = Sheet::new(GRID_COLS, GRID_ROWS, CELL);
        let mut chars = String::new();
        for k in 0..per_page {
            let idx = page * per_page + k;
            if idx >= sample {
                break;
            }
            let g = encoded[idx * encoded.len() / sample];
            sheet.put(k % GRID_COLS, k / GRID_COLS, &cell(out_font, g.gid(), em));
            sheet.frame(k % GRID_COLS, k / GRID_COLS);
            if let Some(c) = plan.items[g.item].target {
                chars.push(c);
            }
        }
        let name = format!("glyphs-{}.png", page + 1);
        save(&sheet, &name)?;
        let _ = write!(html, "<h2>New glyphs, page {}</h2><img src={name}><p class=chars>{chars}</p>", page + 1);
    }
    files.push(("index.html".into(), html.into_bytes()));
    Ok(files)
}
