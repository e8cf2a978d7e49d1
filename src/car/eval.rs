//! Evaluating a placer in font units: place the parts of characters the font has, compose the
//! outlines, rasterise the result in the em box and compare with the font's own glyph.
//!
//! This measures the whole inference path (image-space model → font-unit affines → outlines),
//! unlike the training-time validation, which compares sampler images.

use std::collections::BTreeMap;

use kurbo::{BezPath, Rect, Shape};
use rayon::prelude::*;

use super::train::Metrics;
use crate::error::Result;
use crate::font::SourceFont;
use crate::place::{Part, PlaceRequest, Placer};
use crate::plan::Composition;
use crate::raster;

/// MAE, RMSE and ink IoU per layout code (and "all") of `placer` on `comps`, at `size` pixels.
pub fn evaluate_placer(placer: &dyn Placer, font: &SourceFont, em: Rect, comps: &[Composition], size: usize) -> Result<BTreeMap<String, Metrics>> {
    let mut acc: BTreeMap<String, (usize, f64, f64, f64)> = BTreeMap::new();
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
        let scores: Vec<(String, f64, f64, f64)> = loaded
            .par_iter()
            .zip(placed.par_iter())
            .map(|((c, target, parts), pl)| {
                let mut composed = BezPath::new();
                for (p, placed) in parts.iter().zip(pl) {
                    let mut q = placed.outline.as_deref().cloned().unwrap_or_else(|| p.clone());
                    q.apply_affine(placed.transform);
                    composed.extend(q);
                }
                let a = raster::rasterize_em(&composed, em, size);
                let b = raster::rasterize_em(target, em, size);
                let n = (size * size) as f64;
                let mae = a.iter().zip(&b).map(|(x, y)| (x - y).abs() as f64).sum::<f64>() / n;
                let mse = a.iter().zip(&b).map(|(x, y)| ((x - y) * (x - y)) as f64).sum::<f64>() / n;
                (c.layout.code(), mae, mse, raster::ink_iou(&a, &b))
            })
            .collect();
        for (code, mae, mse, iou) in scores {
            for key in [code, "all".to_string()] {
                let e = acc.entry(key).or_default();
                e.0 += 1;
                e.1 += mae;
                e.2 += mse;
                e.3 += iou;
            }
        }
    }
    Ok(acc
        .into_iter()
        .map(|(k, (n, mae, mse, iou))| {
            let nf = n.max(1) as f64;
            (k, Metrics { n, mae: mae / nf, rmse: (mse / nf).sqrt(), iou: iou / nf })
        })
        .collect())
}
