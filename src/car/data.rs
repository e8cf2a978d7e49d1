//! Training data: the font's own compositions (characters whose parts it also has), rendered as in
//! the paper — the character in its em box, each part centred on its ink box at the em scale.

use std::collections::HashMap;

use kurbo::{BezPath, Rect, Shape};
use rayon::prelude::*;
use skrifa::GlyphId;

use crate::font::SourceFont;
use crate::layout::Layout;
use crate::plan::Composition;
use crate::raster;

/// One training example: indices into `Dataset::parts`.
#[derive(Debug, Clone)]
pub struct Sample {
    pub ch: char,
    pub layout: Layout,
    pub target: usize,
    pub parts: Vec<usize>,
}

/// Images stored as u8 (0..255) to keep the whole data set in memory.
pub struct Dataset {
    pub size: usize,
    pub samples: Vec<Sample>,
    /// Character images (em box).
    pub targets: Vec<Vec<u8>>,
    /// Part images (centred), shared between samples.
    pub parts: Vec<Vec<u8>>,
}

fn to_u8(v: &[f32]) -> Vec<u8> {
    v.iter().map(|&x| (x.clamp(0.0, 1.0) * 255.0).round() as u8).collect()
}

/// Deterministic PRNG (SplitMix64), used for the seeded split, shuffles and flips.
#[derive(Clone)]
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub(crate) fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}

/// Splits compositions (sorted by code point, then shuffled with `seed`) into (train, val): the
/// first `1 - val_fraction` of the shuffled list trains.
pub fn split(mut comps: Vec<Composition>, seed: u64, val_fraction: f64) -> (Vec<Composition>, Vec<Composition>) {
    comps.sort_by_key(|c| c.ch);
    Rng(seed).shuffle(&mut comps);
    let n_train = ((comps.len() as f64) * (1.0 - val_fraction)).round() as usize;
    let val = comps.split_off(n_train.min(comps.len()));
    (comps, val)
}

/// Renders compositions into a data set. Compositions with an empty target or part are skipped.
///
/// With `priors` (one font-unit affine per part of each composition: the prior-framed model's
/// starting placement), each part is drawn in the em box where its prior puts it, one image per
/// sample; otherwise parts are drawn centred and shared between samples.
pub(crate) fn build(font: &SourceFont, em: Rect, comps: &[Composition], size: usize, priors: Option<&[Vec<kurbo::Affine>]>) -> Dataset {
    if let Some(priors) = priors {
        return build_prior(font, em, comps, size, priors);
    }
    let mut gids: Vec<GlyphId> = comps.iter().flat_map(|c| c.parts.iter().map(|p| p.1)).collect();
    gids.sort();
    gids.dedup();
    let outline = |g: GlyphId| -> Option<BezPath> { font.outline(g).ok().filter(|p| p.elements().len() > 1) };
    let part_imgs: Vec<(GlyphId, Option<Vec<u8>>)> = gids
        .par_iter()
        .map(|&g| (g, outline(g).map(|p| to_u8(&raster::rasterize_centred(&p, em, size)))))
        .collect();
    let mut parts = Vec::new();
    let mut part_index: HashMap<GlyphId, usize> = HashMap::new();
    for (g, img) in part_imgs {
        if let Some(img) = img {
            part_index.insert(g, parts.len());
            parts.push(img);
        }
    }
    let targets: Vec<Option<Vec<u8>>> = comps
        .par_iter()
        .map(|c| outline(c.gid).filter(|p| p.bounding_box().area() > 0.0).map(|p| to_u8(&raster::rasterize_em(&p, em, size))))
        .collect();
    let mut samples = Vec::new();
    let mut timgs = Vec::new();
    for (c, t) in comps.iter().zip(targets) {
        let Some(t) = t else { continue };
        let Some(pi) = c.parts.iter().map(|p| part_index.get(&p.1).copied()).collect::<Option<Vec<usize>>>() else { continue };
        samples.push(Sample { ch: c.ch, layout: c.layout, target: timgs.len(), parts: pi });
        timgs.push(t);
    }
    Dataset { size, samples, targets: timgs, parts }
}

fn build_prior(font: &SourceFont, em: Rect, comps: &[Composition], size: usize, priors: &[Vec<kurbo::Affine>]) -> Dataset {
    let outline = |g: GlyphId| -> Option<BezPath> { font.outline(g).ok().filter(|p| p.elements().len() > 1) };
    // Per composition: its target image and part images (None: an empty glyph).
    type Rendered = Option<(Vec<u8>, Vec<Vec<u8>>)>;
    let rendered: Vec<Rendered> = comps
        .par_iter()
        .zip(priors)
        .map(|(c, pr)| {
            let t = outline(c.gid).filter(|p| p.bounding_box().area() > 0.0)?;
            let parts = c
                .parts
                .iter()
                .zip(pr)
                .map(|(p, a)| {
                    let mut o = outline(p.1)?;
                    o.apply_affine(*a);
                    Some(to_u8(&raster::rasterize_em(&o, em, size)))
                })
                .collect::<Option<Vec<_>>>()?;
            Some((to_u8(&raster::rasterize_em(&t, em, size)), parts))
        })
        .collect();
    let mut ds = Dataset { size, samples: Vec::new(), targets: Vec::new(), parts: Vec::new() };
    for (c, r) in comps.iter().zip(rendered) {
        let Some((t, parts)) = r else { continue };
        let first = ds.parts.len();
        let n = parts.len();
        ds.parts.extend(parts);
        ds.samples.push(Sample { ch: c.ch, layout: c.layout, target: ds.targets.len(), parts: (first..first + n).collect() });
        ds.targets.push(t);
    }
    ds
}

/// Flips a row-major square image in place: `horizontal` mirrors left↔right, else top↔bottom.
pub(crate) fn flip(img: &mut [f32], size: usize, horizontal: bool) {
    if horizontal {
        for row in img.chunks_exact_mut(size) {
            row.reverse();
        }
    } else {
        for j in 0..size / 2 {
            for i in 0..size {
                img.swap(j * size + i, (size - 1 - j) * size + i);
            }
        }
    }
}

/// Makes strokes heavier (`dilate`) or lighter in place: the image blended by `amount` (0..1) with
/// its 3×3 max (or min) filter, so at most one pixel per side (the border counts as background).
pub(crate) fn stroke_weight(img: &mut [f32], size: usize, dilate: bool, amount: f32) {
    let src = img.to_vec();
    let at = |x: isize, y: isize| -> f32 {
        if x < 0 || y < 0 || x >= size as isize || y >= size as isize { 0.0 } else { src[y as usize * size + x as usize] }
    };
    for y in 0..size as isize {
        for x in 0..size as isize {
            let mut v = at(x, y);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let n = at(x + dx, y + dy);
                    v = if dilate { v.max(n) } else { v.min(n) };
                }
            }
            let k = y as usize * size + x as usize;
            img[k] = src[k] + amount * (v - src[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_is_deterministic_and_disjoint() {
        let comps: Vec<Composition> = (0..100u32)
            .map(|i| Composition {
                ch: char::from_u32(0x4E00 + i).unwrap(),
                gid: GlyphId::new(i),
                layout: Layout::LeftRight,
                parts: vec![],
            })
            .collect();
        let (a, b) = split(comps.clone(), 30, 0.2);
        let (a2, _) = split(comps.into_iter().rev().collect(), 30, 0.2);
        assert_eq!((a.len(), b.len()), (80, 20));
        assert_eq!(a.iter().map(|c| c.ch).collect::<Vec<_>>(), a2.iter().map(|c| c.ch).collect::<Vec<_>>());
        assert!(a.iter().all(|x| b.iter().all(|y| y.ch != x.ch)));
        // Shuffled, not the identity order.
        assert_ne!(a.iter().take(10).map(|c| c.ch as u32 - 0x4E00).collect::<Vec<_>>(), (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn stroke_weight_grows_and_shrinks_ink() {
        // A 3-pixel-wide vertical bar in a 9×9 image.
        let bar: Vec<f32> = (0..81).map(|k| if (3..6).contains(&(k % 9)) { 1.0 } else { 0.0 }).collect();
        let ink = |v: &[f32]| v.iter().sum::<f32>();
        let mut heavy = bar.clone();
        stroke_weight(&mut heavy, 9, true, 1.0);
        assert_eq!(ink(&heavy), 5.0 * 9.0);
        let mut light = bar.clone();
        stroke_weight(&mut light, 9, false, 1.0);
        assert_eq!(ink(&light), 1.0 * 7.0, "eroded to the centre column, borders are background");
        let mut half = bar.clone();
        stroke_weight(&mut half, 9, true, 0.5);
        assert_eq!(ink(&half), 4.0 * 9.0);
        let mut none = bar.clone();
        stroke_weight(&mut none, 9, false, 0.0);
        assert_eq!(none, bar);
    }

    #[test]
    fn flips_are_involutions_and_move_pixels() {
        let mut img: Vec<f32> = (0..9).map(|x| x as f32).collect();
        flip(&mut img, 3, true);
        assert_eq!(img, vec![2., 1., 0., 5., 4., 3., 8., 7., 6.]);
        flip(&mut img, 3, true);
        flip(&mut img, 3, false);
        assert_eq!(img, vec![6., 7., 8., 3., 4., 5., 0., 1., 2.]);
    }
}
