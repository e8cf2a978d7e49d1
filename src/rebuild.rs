//! The rebuild test: which parts-in-slots this font's own characters are not rebuilt from.
//!
//! An IDS can be valid and still not say how a character is drawn: 斗 ⿽十⺀, 月 ⿵⺆二, 占 ⿱⺊口,
//! 孒 ⿰了一 describe strokes that cross or touch, and composing their parts as the layout says
//! gives another shape, with every part present — a glyph the self-check cannot see as wrong, since
//! every placer draws it the same wrong way. The font itself knows: before planning, each of its
//! compositions (characters it has, with parts it has) is rebuilt from its parts — by the harvest
//! placer for the default, the geometric placer for the others (`Pipeline::distrusted`), the
//! character's own glyph never a source of forms — and compared with the designer's glyph
//! (chamfer at [`SIZE`] px). A part in a slot (卜 under ⿱) whose rebuilds are far off — their
//! median over [`FACTOR`] × the median of all the font's rebuilds and over [`FLOOR`] % of the em,
//! over at least [`MIN_REBUILDS`] characters — is distrusted, and the plan ranks sequences with
//! it down or skips the character (`plan::Distrusted`).
//!
//! The harvest placer rebuilds with the geometric placer as its fallback: CAR over every
//! composition would cost more than the completion. In `eval` the compositions are the training
//! split, so the held-out characters' own glyphs are never seen.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::check::{self, FontFigures};
use crate::compose::{self, ComposeOptions};
use crate::error::Result;
use crate::font::SourceFont;
use crate::metrics;
use crate::place::Placer;
use crate::plan::{Composition, Distrusted, Plan, PlanItem, Slot};
use crate::raster;

/// Raster size of the comparison (px per em; the self-check's). Drawn without anti-aliasing: the
/// chamfer thresholds the ink anyway.
pub const SIZE: usize = check::CHECK_SIZE;
/// A slot is distrusted when the median chamfer of its rebuilds is over this many times the
/// font's median. With [`MIN_REBUILDS`], chosen on the development fonts among 2, 2.5, 3 × 2, 3
/// rebuilds (docs/results.md, "The rebuild test"): the one that halves their share of held-out
/// glyphs over 4 % of the em with the fewest characters skipped that were not far off.
pub const FACTOR: f64 = 2.0;
/// ... and over this share of the em (%) whatever the font's median: a slot whose rebuilds are
/// off by less is placed a little off, not drawn as another shape. Chosen on the development
/// fonts among 0, 2.5 and 3: on Noto Serif CJK SC (font median 1.1 %) 2.5 skips 64 held-out
/// characters instead of 112 with the same share over 4 % (the 48 it keeps: 34 under 2 %); 3
/// gives back half of that share's fall. TW-Kai (median 1.7 %) is the same under all three.
pub const FLOOR: f64 = 2.5;
/// Rebuilds a slot needs before it is judged: one or two far-off characters are not a pattern
/// (with two, a small font's common slots — 冫 of 冰 in a 400-character subset — were distrusted).
pub const MIN_REBUILDS: usize = 3;

/// Compositions a font needs for the test. Below this every slot has a handful of rebuilds placed
/// from statistics of a few hundred characters, and scarcity is blamed on slots: on the
/// 400-character test fixtures, 宀 at the top of ⿱ (字 安 宋 rebuilt 3.2–3.8 % of the em off)
/// would have skipped 147 characters. A released CJK font has several thousand.
pub const MIN_COMPOSITIONS: usize = 1000;

/// Rebuilds every composition with `placer` and returns the distrusted slots (none when the font
/// has fewer than [`MIN_COMPOSITIONS`]).
pub fn distrusted(font: &SourceFont, comps: &[Composition], placer: &dyn Placer, opts: &ComposeOptions) -> Result<Distrusted> {
    if comps.len() < MIN_COMPOSITIONS {
        log::info!("rebuild test: {} compositions, fewer than {MIN_COMPOSITIONS}: no slot is judged", comps.len());
        return Ok(Distrusted::default());
    }
    let (errors, figures) = rebuild_errors(font, comps, placer, opts)?;
    let d = Distrusted { figures, ..judge(comps, &errors, FACTOR, MIN_REBUILDS, FLOOR) };
    log::info!("rebuild test: {} compositions rebuilt by {}, {} parts-in-slots distrusted (font median {:.1} % of the em)", comps.len(), placer.name(), d.slots.len(), d.font_median);
    Ok(d)
}

/// The chamfer of each composition's rebuild against the font's own glyph, % of the em (`None`
/// when a glyph cannot be drawn), and the median ink of the own glyphs (what the self-check
/// measures a new glyph's against, `check::FontFigures`).
pub fn rebuild_errors(font: &SourceFont, comps: &[Composition], placer: &dyn Placer, opts: &ComposeOptions) -> Result<(Vec<Option<f64>>, FontFigures)> {
    let em = font.em_box();
    let items = comps.iter().map(|c| PlanItem::of_composition(c, String::new())).collect();
    let plan = Plan { items, ..Plan::default() };
    let glyphs = compose::compose_with(font, &plan, placer, None, em, opts, &|_, _| {})?;
    let measured: Vec<Option<(f64, f64)>> = comps
        .par_iter()
        .zip(&glyphs)
        .map(|(c, g)| {
            let truth = font.outline(c.gid).ok()?;
            let t = raster::rasterize_em_aliased(&truth, em, SIZE);
            let r = raster::rasterize_em_aliased(&g.outline.to_path(), em, SIZE);
            Some((100.0 * metrics::chamfer(&r, &t, SIZE) / SIZE as f64, check::ink_share(&t, SIZE)))
        })
        .collect();
    let mut inks: Vec<f64> = measured.iter().flatten().map(|&(_, ink)| ink).collect();
    let figures = FontFigures { ink: median(&mut inks) };
    Ok((measured.into_iter().map(|m| m.map(|(e, _)| e)).collect(), figures))
}

/// The slots whose rebuilds' median error is over `factor` × the font's median and over `floor`
/// (% of the em), among slots with at least `min` rebuilds.
pub fn judge(comps: &[Composition], errors: &[Option<f64>], factor: f64, min: usize, floor: f64) -> Distrusted {
    let mut all: Vec<f64> = errors.iter().flatten().copied().collect();
    let font_median = median(&mut all);
    let mut by_slot: HashMap<Slot, Vec<f64>> = HashMap::new();
    for (c, e) in comps.iter().zip(errors) {
        let Some(e) = e else { continue };
        for (k, &(part, _)) in c.parts.iter().enumerate() {
            by_slot.entry((c.layout, k, part)).or_default().push(*e);
        }
    }
    let rebuilt: HashMap<Slot, (f64, usize)> = by_slot
        .into_iter()
        .filter(|(_, v)| v.len() >= min)
        .map(|(s, mut v)| (s, (median(&mut v), v.len())))
        .collect();
    let slots = rebuilt.iter().filter(|(_, (m, _))| *m > (factor * font_median).max(floor)).map(|(s, v)| (*s, *v)).collect();
    Distrusted { slots, font_median, rebuilt, judged: true, ..Distrusted::default() }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}
