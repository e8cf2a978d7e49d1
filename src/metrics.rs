//! Image metrics: one generated image against its truth, and their means per layout.
//!
//! Both `fontcomplete eval` (glyphs rasterised in the em box) and the training-time validation of
//! CAR (sampler images) measure with these. Images are row-major, values in [0, 1], 1 = ink.
//!
//! * MAE: mean |g − t| over the pixels; MSE: mean squared pixel error. Over several images the
//!   RMSE is `sqrt(mean over images of their MSE)` (all images have the same pixel count, so this
//!   is the RMSE over all pixels, as torchmetrics computes it over a data set);
//! * IoU: ink intersection over union, ink = value ≥ 0.5 ([`crate::raster::ink_iou`]; 1 when both
//!   are empty);
//! * chamfer: see [`chamfer`] — symmetric mean distance between the ink boundaries, in pixels.
//!   The training-time validation does not measure it ([`Metrics::pixels`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::raster;

/// Figures of one generated image against its truth.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Metrics {
    pub mae: f64,
    /// Mean squared pixel error (the RMSE over several images is the root of the mean of these).
    pub mse: f64,
    pub iou: f64,
    /// NaN when not measured ([`Metrics::pixels`]); such figures are not serialised.
    #[serde(skip_serializing_if = "not_measured")]
    pub chamfer: f64,
}

fn not_measured(v: &f64) -> bool {
    v.is_nan()
}

fn unmeasured() -> f64 {
    f64::NAN
}

impl Metrics {
    /// All figures of a `size × size` image `g` against the truth `t`.
    pub fn of(g: &[f32], t: &[f32], size: usize) -> Metrics {
        Metrics { chamfer: chamfer(g, t, size), ..Metrics::pixels(g, t) }
    }

    /// The pixel figures only (MAE, MSE, IoU); chamfer is not measured (NaN).
    pub fn pixels(g: &[f32], t: &[f32]) -> Metrics {
        Metrics { mae: mae(g, t), mse: mse(g, t), iou: raster::ink_iou(g, t), chamfer: f64::NAN }
    }
}

/// All figures of one generated image `g` against the truth `t` ([`Metrics::of`]).
pub fn metrics(g: &[f32], t: &[f32], size: usize) -> Metrics {
    Metrics::of(g, t, size)
}

/// Mean absolute pixel difference (0 for empty images).
pub fn mae(a: &[f32], b: &[f32]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.iter().zip(b).map(|(x, y)| (x - y).abs() as f64).sum::<f64>() / a.len() as f64
}

/// Mean squared pixel difference (0 for empty images).
pub fn mse(a: &[f32], b: &[f32]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.iter().zip(b).map(|(x, y)| ((x - y) as f64).powi(2)).sum::<f64>() / a.len() as f64
}

/// Ink mask: value ≥ 0.5.
pub(crate) fn ink_mask(img: &[f32]) -> Vec<bool> {
    img.iter().map(|&v| v >= 0.5).collect()
}

/// Boundary of an ink mask: ink pixels with at least one 4-neighbour that is not ink or outside
/// the image.
pub(crate) fn boundary(mask: &[bool], size: usize) -> Vec<bool> {
    let mut out = vec![false; mask.len()];
    for j in 0..size {
        for i in 0..size {
            let k = j * size + i;
            if !mask[k] {
                continue;
            }
            let edge = i == 0 || j == 0 || i + 1 == size || j + 1 == size;
            out[k] = edge || !mask[k - 1] || !mask[k + 1] || !mask[k - size] || !mask[k + size];
        }
    }
    out
}

/// Squared distance (pixels, along the column) from every pixel to the nearest `true` pixel of
/// its column in `mask` ([`FAR`] in a column without one): the rows above and the rows below,
/// each in one pass over the rows that treats all columns alike (no branch: the compiler
/// vectorises it).
fn column_distances(mask: &[bool], size: usize) -> Vec<u32> {
    // Rows to the nearest pixel above (then below); from NONE up, no pixel yet.
    const NONE: u32 = 1 << 15;
    let mut run = vec![NONE; size];
    let mut above = vec![0u32; mask.len()];
    for (row, out) in mask.chunks_exact(size).zip(above.chunks_exact_mut(size)) {
        for ((r, &m), o) in run.iter_mut().zip(row).zip(out.iter_mut()) {
            *r = if m { 0 } else { (*r + 1).min(NONE) };
            *o = *r;
        }
    }
    run.fill(NONE);
    let mut g = above;
    for (row, out) in mask.chunks_exact(size).zip(g.chunks_exact_mut(size)).rev() {
        for ((r, &m), o) in run.iter_mut().zip(row).zip(out.iter_mut()) {
            *r = if m { 0 } else { (*r + 1).min(NONE) };
            let d = (*o).min(*r);
            *o = if d >= NONE { FAR } else { d * d };
        }
    }
    g
}

/// "No pixel in this column": larger than any squared distance in an image, small enough to add
/// one to.
const FAR: u32 = 1 << 30;

/// Chamfer distance between the ink of two `size × size` images, in pixels.
///
/// Ink is value ≥ 0.5; the *boundary* of the ink is its ink pixels that have a non-ink (or
/// out-of-image) 4-neighbour. With `A`, `B` the boundary pixel sets and `d(p, S)` the Euclidean
/// distance between the centre of pixel `p` and the nearest pixel centre of `S`:
///
/// `chamfer = ½ · ( mean_{p∈A} d(p, B) + mean_{q∈B} d(q, A) )`
///
/// (the symmetric mean of the two directed means). Identical images give 0; a filled square
/// shifted by `k` pixels gives less than `k` (boundary pixels along the shift overlap).
/// Edge cases: both images empty → 0; exactly one empty → the image diagonal `size·√2`, the
/// largest distance possible, so that a missing glyph counts as the worst case instead of NaN.
pub fn chamfer(a: &[f32], b: &[f32], size: usize) -> f64 {
    let ba = boundary(&ink_mask(a), size);
    let bb = boundary(&ink_mask(b), size);
    let na = ba.iter().filter(|&&x| x).count();
    let nb = bb.iter().filter(|&&x| x).count();
    match (na, nb) {
        (0, 0) => return 0.0,
        (0, _) | (_, 0) => return size as f64 * std::f64::consts::SQRT_2,
        _ => {}
    }
    // The exact distance from each boundary pixel of one image to the other's boundary: the
    // nearest of the other's column distances on the pixel's row, each plus its horizontal offset
    // squared. Only the boundary pixels are asked (a few hundred of the 1,600 at the self-check's
    // 40 px), so this costs a fraction of a full distance transform (which gives the same values:
    // test `chamfer_matches_brute_force`); the self-check and the rebuild test take one chamfer
    // per glyph.
    let (ca, cb) = (column_distances(&ba, size), column_distances(&bb, size));
    let directed = |from: &[bool], n: usize, to: &[u32]| -> f64 {
        from.iter()
            .enumerate()
            .filter(|(_, f)| **f)
            .map(|(k, _)| {
                let (y, x) = (k / size, k % size);
                let row = &to[y * size..(y + 1) * size];
                // Outward from the pixel's own column: a column `r` away adds r², so none
                // further than the nearest found so far can be nearer.
                let mut d = row[x];
                for r in 1..size {
                    let r2 = (r * r) as u32;
                    if r2 >= d {
                        break;
                    }
                    if let Some(&g) = x.checked_sub(r).map(|i| &row[i]) {
                        d = d.min(g + r2);
                    }
                    if let Some(&g) = row.get(x + r) {
                        d = d.min(g + r2);
                    }
                }
                (d as f64).sqrt()
            })
            .sum::<f64>()
            / n as f64
    };
    0.5 * (directed(&ba, na, &cb) + directed(&bb, nb, &ca))
}

/// Means over images: MAE, RMSE (root of the mean MSE), IoU, chamfer (NaN when not measured,
/// and then not serialised).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Summary {
    pub n: usize,
    pub mae: f64,
    pub rmse: f64,
    pub iou: f64,
    #[serde(skip_serializing_if = "not_measured", default = "unmeasured")]
    pub chamfer: f64,
}

impl Summary {
    /// The means of `ms`, summed in order (all zero when there are none).
    pub fn of<'a>(ms: impl IntoIterator<Item = &'a Metrics>) -> Summary {
        let mut s = Sums::default();
        for m in ms {
            s.add(m);
        }
        s.summary()
    }
}

/// Running sums of figures.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: usize,
    mae: f64,
    mse: f64,
    iou: f64,
    chamfer: f64,
}

impl Sums {
    fn add(&mut self, m: &Metrics) {
        self.n += 1;
        self.mae += m.mae;
        self.mse += m.mse;
        self.iou += m.iou;
        self.chamfer += m.chamfer;
    }

    fn summary(&self) -> Summary {
        if self.n == 0 {
            return Summary::default();
        }
        let n = self.n as f64;
        Summary { n: self.n, mae: self.mae / n, rmse: (self.mse / n).sqrt(), iou: self.iou / n, chamfer: self.chamfer / n }
    }
}

/// Means per key (a layout code, a layout class, "all", ...): each image is added to the keys it
/// counts for, and every key's figures are summed in the order the images were added.
#[derive(Debug, Default)]
pub(crate) struct MetricsAcc(BTreeMap<String, Sums>);

impl MetricsAcc {
    /// Counts `m` for `key`.
    pub(crate) fn add(&mut self, key: &str, m: &Metrics) {
        match self.0.get_mut(key) {
            Some(s) => s.add(m),
            None => {
                let mut s = Sums::default();
                s.add(m);
                self.0.insert(key.to_string(), s);
            }
        }
    }

    /// The means of `key` (all zero when nothing was added to it).
    pub(crate) fn summary(&self, key: &str) -> Summary {
        self.0.get(key).map(Sums::summary).unwrap_or_default()
    }

    /// The means of every key that had images.
    pub(crate) fn finish(self) -> BTreeMap<String, Summary> {
        self.0.into_iter().map(|(k, s)| (k, s.summary())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chamfer by its definition: every boundary pixel against every boundary pixel.
    fn brute_chamfer(a: &[f32], b: &[f32], size: usize) -> f64 {
        let (ba, bb) = (boundary(&ink_mask(a), size), boundary(&ink_mask(b), size));
        let pts = |m: &[bool]| -> Vec<(f64, f64)> { (0..m.len()).filter(|&k| m[k]).map(|k| ((k % size) as f64, (k / size) as f64)).collect() };
        let (pa, pb) = (pts(&ba), pts(&bb));
        match (pa.len(), pb.len()) {
            (0, 0) => return 0.0,
            (0, _) | (_, 0) => return size as f64 * std::f64::consts::SQRT_2,
            _ => {}
        }
        let directed = |from: &[(f64, f64)], to: &[(f64, f64)]| -> f64 {
            from.iter().map(|p| to.iter().map(|q| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2)).fold(f64::MAX, f64::min).sqrt()).sum::<f64>() / from.len() as f64
        };
        0.5 * (directed(&pa, &pb) + directed(&pb, &pa))
    }

    #[test]
    fn chamfer_matches_brute_force() {
        // Images from sparse to dense, with empty rows and columns (a fixed LCG: repeatable).
        let mut seed = 12345u64;
        let mut image = |size: usize, density: f64| -> Vec<f32> {
            (0..size * size)
                .map(|_| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    if ((seed >> 33) as f64 / (1u64 << 31) as f64) < density { 1.0 } else { 0.0 }
                })
                .collect()
        };
        for size in [9, 23, 40] {
            for (da, db) in [(0.0, 0.0), (0.0, 0.3), (0.005, 0.05), (0.05, 0.3), (0.3, 0.9), (0.9, 0.6), (0.6, 0.6)] {
                let (a, b) = (image(size, da), image(size, db));
                assert_eq!(chamfer(&a, &b, size), brute_chamfer(&a, &b, size), "size {size}, densities {da} / {db}");
            }
        }
        // A filled square shifted by two pixels.
        let size = 16;
        let sq = |x0: usize| -> Vec<f32> { (0..size * size).map(|k| if (4..10).contains(&(k / size)) && (x0..x0 + 6).contains(&(k % size)) { 1.0 } else { 0.0 }).collect() };
        let c = chamfer(&sq(3), &sq(5), size);
        assert_eq!(c, brute_chamfer(&sq(3), &sq(5), size));
        assert!(c > 0.0 && c < 2.0, "{c}");
    }

    #[test]
    fn accumulator_means_per_key_and_unmeasured_chamfer() {
        let a = Metrics { mae: 0.1, mse: 0.04, iou: 0.5, chamfer: f64::NAN };
        let b = Metrics { mae: 0.3, mse: 0.16, iou: 1.0, chamfer: f64::NAN };
        let mut acc = MetricsAcc::default();
        for (k, m) in [("NL01", &a), ("NL02", &b)] {
            acc.add(k, m);
            acc.add("all", m);
        }
        let all = acc.summary("all");
        assert_eq!(all.n, 2);
        assert!((all.mae - 0.2).abs() < 1e-12 && (all.rmse - 0.1f64.sqrt()).abs() < 1e-12);
        assert_eq!(acc.summary("NL03").n, 0);
        // Training records keep their former form: no chamfer when it was not measured.
        let json = serde_json::to_value(all).unwrap();
        assert!(json.get("chamfer").is_none(), "{json}");
        let back: Summary = serde_json::from_value(json).unwrap();
        assert!(back.chamfer.is_nan());
        let measured = Summary::of(&[Metrics { chamfer: 2.0, ..a }]);
        assert_eq!(serde_json::to_value(measured).unwrap()["chamfer"], 2.0);
        assert_eq!(acc.finish().keys().cloned().collect::<Vec<_>>(), vec!["NL01", "NL02", "all"]);
    }
}
