//! Composition: run the placer over the plan, wave by wave, and transform the parts' outlines.
//!
//! Items of the same dependency depth form one wave and go to the placer as one batch; a wave's
//! composed outlines are the parts of later waves (generated characters become components).

use std::collections::HashMap;

use kurbo::{Affine, BezPath, Rect, Shape};
use skrifa::GlyphId;

use crate::error::{Error, Result};
use crate::font::SourceFont;
use crate::place::{Part, PlaceRequest, Placer};
use crate::plan::{Plan, Source};

/// A composed glyph, ready for the writer.
#[derive(Debug, Clone)]
pub struct ComposedGlyph {
    /// Index of the plan item.
    pub item: usize,
    /// Glyph id in the output font (numGlyphs of the source + rank among the plan's encoded
    /// items), `None` for an unencoded intermediate: intermediates are composed (later items are
    /// placed with their outlines) but cost no glyph, since the items that use them reference
    /// their parts directly.
    pub gid: Option<GlyphId>,
    /// The whole outline in font units (parts transformed and concatenated).
    pub outline: BezPath,
    /// The glyphs the outline is made of and where they went: one per part, with intermediates
    /// expanded into their own parts (affines composed), so every id here is a glyph of the output.
    pub components: Vec<(GlyphId, Affine)>,
    /// The placer's affine for each part, in plan order (before intermediates are expanded).
    pub transforms: Vec<Affine>,
    /// For each part, the character its outline was harvested from, when the placer replaced it.
    pub harvested_from: Vec<Option<char>>,
    /// Whether `components` describe the outline exactly (a TrueType composite can be written).
    /// False when the placer replaced a part's outline.
    pub composable: bool,
}

impl ComposedGlyph {
    /// The output glyph id of an encoded item (glyph 0 for an intermediate, which is never written).
    pub fn gid(&self) -> GlyphId {
        self.gid.unwrap_or(GlyphId::NOTDEF)
    }
}

/// Output glyph id of every plan item: encoded items get `num_glyphs, num_glyphs + 1, …` in plan
/// order; intermediates get none.
pub fn output_gids(plan: &Plan, num_glyphs: u16) -> Vec<Option<GlyphId>> {
    let mut next = num_glyphs as u32;
    plan.items
        .iter()
        .map(|it| {
            it.target.map(|_| {
                next += 1;
                GlyphId::new(next - 1)
            })
        })
        .collect()
}

/// Progress callback: (items done, items total).
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Places and composes every item of the plan.
pub fn compose(font: &SourceFont, plan: &Plan, placer: &dyn Placer, em: Rect, progress: Progress<'_>) -> Result<Vec<ComposedGlyph>> {
    let n = plan.items.len();
    let mut out: Vec<Option<ComposedGlyph>> = vec![None; n];
    let mut existing: HashMap<GlyphId, (BezPath, Rect)> = HashMap::new();
    let max_depth = plan.items.iter().map(|i| i.depth).max().unwrap_or(0);
    let gids = output_gids(plan, font.num_glyphs);
    let mut done = 0;
    for depth in 1..=max_depth {
        let wave: Vec<usize> = (0..n).filter(|&i| plan.items[i].depth == depth).collect();
        // Load the existing parts of this wave once.
        for &i in &wave {
            for p in &plan.items[i].parts {
                if let Source::Existing(g) = p.source {
                    if let std::collections::hash_map::Entry::Vacant(e) = existing.entry(g) {
                        let o = font.outline(g)?;
                        let b = o.bounding_box();
                        e.insert((o, b));
                    }
                }
            }
        }
        // Composed parts' bounding boxes, computed once per wave.
        let planned_bbox: HashMap<usize, Rect> = wave
            .iter()
            .flat_map(|&i| plan.items[i].parts.iter())
            .filter_map(|p| match p.source {
                Source::Planned(j) => out[j].as_ref().map(|g| (j, g.outline.bounding_box())),
                _ => None,
            })
            .collect();
        // Batches keep memory bounded and let the placer parallelise inside a batch.
        for chunk in wave.chunks(4096) {
            let requests: Vec<PlaceRequest<'_>> = chunk
                .iter()
                .map(|&i| {
                    let item = &plan.items[i];
                    let parts = item
                        .parts
                        .iter()
                        .map(|p| match p.source {
                            Source::Existing(g) => {
                                let (o, b) = &existing[&g];
                                Ok(Part { outline: o, bbox: *b, ch: p.ch })
                            }
                            Source::Planned(j) => {
                                let g = out[j].as_ref().ok_or_else(|| Error::Usage(format!("plan order broken at item {i}")))?;
                                Ok(Part { outline: &g.outline, bbox: planned_bbox[&j], ch: p.ch })
                            }
                        })
                        .collect::<Result<Vec<_>>>()?;
                    Ok(PlaceRequest { layout: item.layout, parts })
                })
                .collect::<Result<Vec<_>>>()?;
            let transforms = placer.place_forms(em, &requests)?;
            if transforms.len() != requests.len() {
                return Err(Error::Usage(format!("placer '{}' returned {} placements for {} requests", placer.name(), transforms.len(), requests.len())));
            }
            if transforms.iter().zip(&requests).any(|(ts, r)| ts.len() != r.parts.len()) {
                return Err(Error::Usage(format!("placer '{}' returned the wrong number of transforms", placer.name())));
            }
            let composed: Vec<ComposedGlyph> = chunk
                .iter()
                .zip(requests.iter().zip(&transforms))
                .map(|(&i, (req, ts))| {
                    let mut outline = BezPath::new();
                    for (p, t) in req.parts.iter().zip(ts) {
                        let own = t.outline.as_deref().unwrap_or(p.outline);
                        outline.extend(transform_path(own, t.transform));
                    }
                    let mut components = Vec::with_capacity(ts.len());
                    let mut composable = ts.iter().all(|t| t.outline.is_none());
                    for (p, t) in plan.items[i].parts.iter().zip(ts) {
                        match p.source {
                            Source::Existing(g) => components.push((g, t.transform)),
                            Source::Planned(j) => match (gids[j], out[j].as_ref()) {
                                (Some(g), _) => components.push((g, t.transform)),
                                (None, Some(inter)) => {
                                    composable &= inter.composable;
                                    components.extend(inter.components.iter().map(|(g, t2)| (*g, t.transform * *t2)));
                                }
                                (None, None) => {}
                            },
                        }
                    }
                    ComposedGlyph { item: i, gid: gids[i], outline, components, transforms: ts.iter().map(|t| t.transform).collect(), harvested_from: ts.iter().map(|t| t.from).collect(), composable }
                })
                .collect();
            drop(requests);
            for c in composed {
                let i = c.item;
                out[i] = Some(c);
            }
            done += chunk.len();
            progress(done, n);
        }
    }
    out.into_iter().enumerate().map(|(i, g)| g.ok_or_else(|| Error::Usage(format!("plan item {i} was never composed")))).collect()
}

/// Applies an affine to every control point (the outline stays exactly as drawn, only moved).
pub fn transform_path(path: &BezPath, t: Affine) -> BezPath {
    let mut p = path.clone();
    p.apply_affine(t);
    p
}
