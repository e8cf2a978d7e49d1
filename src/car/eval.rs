//! Evaluating a placer in font units: place the parts of characters the font has, compose the
//! outlines, rasterise the result in the em box and compare with the font's own glyph.
//!
//! This measures the whole inference path (image-space model → font-unit affines → outlines),
//! unlike the training-time validation, which compares sampler images.

use std::collections::BTreeMap;

use kurbo::{BezPath, Rect, Shape};
use rayon::prelude::*;

use super::train::{Metrics, MetricsAcc};
use crate::error::Result;
use crate::font::SourceFont;
use crate::place::{Part, PlaceRequest, Placer};
use crate::plan::Composition;
use crate::raster;

/// MAE, RMSE and ink IoU per layout code (and "all") of `placer` on `comps`, at `size` pixels.
pub fn evaluate_placer(placer: &dyn Placer, font: &SourceFont, em: Rect, comps: &[Composition], size: usize) -> Result<BTreeMap<String, Metrics>> {
    let mut acc = MetricsAcc::default();
    for chunk in comps.chunks(256) {
        let loaded: Vec<(&Composition, BezPath, Vec<BezPath>)> = chunk
            .par_iter()
            .filter_map(|c| {
                let t = font.outline(c.gid).ok()?;
                let parts: Option<Vec<BezPath>> = c.parts.iter().map(|p| font.outline(p.1).ok()).collect();
                Some((c, t, parts?))
            })
            .filter(|(_, t, ps)| t.elements().len() > 1 && ps.iter().all(|p| p.elements().len() > 1))
            .collect();
        let reqs: Vec<PlaceRequest> = loaded
            .iter()
            .map(|(c, _, ps)| PlaceRequest {
                layout: c.layout,
                parts: ps.iter().zip(&c.parts).map(|(p, (ch, _))| Part { outline: p, bbox: p.bounding_box(), ch: Some(*ch) }).collect(),
            })
            .collect();
        let placed = placer.place_forms(em, &reqs)?;
        let scores: Vec<(String, Vec<f32>, Vec<f32>)> = loaded
            .par_iter()
            .zip(placed.par_iter())
            .map(|((c, target, parts), pl)| {
                let mut composed = BezPath::new();
                for (p, placed) in parts.iter().zip(pl) {
                    let mut q = placed.outline.as_deref().cloned().unwrap_or_else(|| p.clone());
                    q.apply_affine(placed.transform);
                    composed.extend(q);
                }
                (c.layout.code(), raster::rasterize_em(&composed, em, size), raster::rasterize_em(target, em, size))
            })
            .collect();
        for (code, a, b) in scores {
            acc.add(code, &a, &b);
        }
    }
    Ok(acc.finish())
}
