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

/// The ink boundary of an image, one bit per pixel (bit `x` of row `y`'s words): the ink (value
/// ≥ 0.5) pixels with a 4-neighbour that is not ink or outside the image. Words of 64 pixels let
/// a row's boundary be found with a few shifts and masks instead of a test per pixel: the
/// self-check and the rebuild test take a chamfer per glyph.
struct BoundaryBits {
    size: usize,
    /// Words per row.
    words: usize,
    bits: Vec<u64>,
}

impl BoundaryBits {
    fn of(img: &[f32], size: usize) -> BoundaryBits {
        let words = size.div_ceil(64);
        if size == 0 {
            return BoundaryBits { size, words, bits: Vec::new() };
        }
        let mut ink = vec![0u64; words * size];
        for (row, out) in img.chunks_exact(size).zip(ink.chunks_exact_mut(words)) {
            for (w, px) in out.iter_mut().zip(row.chunks(64)) {
                *w = px.iter().enumerate().fold(0u64, |acc, (i, &v)| acc | (((v >= 0.5) as u64) << i));
            }
        }
        // Pixels with a left and a right neighbour inside the image.
        let inner: Vec<u64> = (0..words)
            .map(|w| {
                let n = (size - 64 * w).min(64);
                let mut m = if n == 64 { !0 } else { (1u64 << n) - 1 };
                if w == 0 {
                    m &= !1;
                }
                if w == words - 1 {
                    m &= !(1u64 << (n - 1));
                }
                m
            })
            .collect();
        let mut bits = vec![0u64; words * size];
        for y in 0..size {
            for w in 0..words {
                let m = ink[y * words + w];
                if m == 0 || y == 0 || y + 1 == size {
                    bits[y * words + w] = m;
                    continue;
                }
                // Neighbours left (bit x − 1) and right (bit x + 1), across word edges.
                let left = (m << 1) | if w > 0 { ink[y * words + w - 1] >> 63 } else { 0 };
                let right = (m >> 1) | if w + 1 < words { ink[y * words + w + 1] << 63 } else { 0 };
                let interior = m & left & right & ink[(y - 1) * words + w] & ink[(y + 1) * words + w] & inner[w];
                bits[y * words + w] = m & !interior;
            }
        }
        BoundaryBits { size, words, bits }
    }

    fn count(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Calls `each(y, x)` for every boundary pixel, in row-major order.
    fn for_each_pixel(&self, mut each: impl FnMut(usize, usize)) {
        for (k, &word) in self.bits.iter().enumerate() {
            let (y, base) = (k / self.words, 64 * (k % self.words));
            let mut rest = word;
            while rest != 0 {
                each(y, base + rest.trailing_zeros() as usize);
                rest &= rest - 1;
            }
        }
    }

    /// Horizontal distance from column `x` to the nearest boundary pixel of row `y` (`None`: the
    /// row has none): the lowest set bit at or right of `x` and the highest at or left of it.
    fn nearest_in_row(&self, y: usize, x: usize) -> Option<usize> {
        let row = &self.bits[y * self.words..(y + 1) * self.words];
        let (w, b) = (x / 64, x % 64);
        if let [word] = row {
            // One word (images up to 64 px, the self-check's and the rebuild test's): shifts
            // instead of the masked search below, half its cost in a full completion.
            let (right, left) = (word >> b, word << (63 - b));
            return match (right != 0, left != 0) {
                (true, true) => Some((right.trailing_zeros() as usize).min(left.leading_zeros() as usize)),
                (true, false) => Some(right.trailing_zeros() as usize),
                (false, true) => Some(left.leading_zeros() as usize),
                (false, false) => None,
            };
        }
        // The words from x's outward, x's own masked to the bits at or right (left) of x.
        let right = (w..row.len()).find_map(|j| {
            let m = if j == w { row[j] & (!0u64 << b) } else { row[j] };
            (m != 0).then(|| 64 * j + m.trailing_zeros() as usize - x)
        });
        let left = (0..=w).rev().find_map(|j| {
            let m = if j == w { row[j] & (!0u64 >> (63 - b)) } else { row[j] };
            (m != 0).then(|| x - (64 * j + 63 - m.leading_zeros() as usize))
        });
        match (right, left) {
            (Some(r), Some(l)) => Some(r.min(l)),
            (r, l) => r.or(l),
        }
    }

    /// Squared distance from pixel (y, x) to the nearest boundary pixel (the boundary is not
    /// empty): rows outward from `y`, the nearest pixel of each found with bit scans, until the
    /// rows left are further than the nearest found (row `y ± r` adds r²). Most pixels of two
    /// similar images have a pixel of the other a row or two away, so this asks few rows.
    fn squared_distance(&self, y: usize, x: usize) -> u32 {
        let mut best = u32::MAX;
        for r in 0..self.size {
            let r2 = (r * r) as u32;
            if r2 >= best {
                break;
            }
            for yy in [y.checked_sub(r), (r > 0).then_some(y + r).filter(|&v| v < self.size)].into_iter().flatten() {
                if let Some(dx) = self.nearest_in_row(yy, x) {
                    best = best.min((dx * dx) as u32 + r2);
                }
            }
        }
        best
    }
}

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
    let ba = BoundaryBits::of(a, size);
    let bb = BoundaryBits::of(b, size);
    let na = ba.count();
    let nb = bb.count();
    match (na, nb) {
        (0, 0) => return 0.0,
        (0, _) | (_, 0) => return size as f64 * std::f64::consts::SQRT_2,
        _ => {}
    }
    // The exact distance from each boundary pixel of one image to the other's boundary (the same
    // values as a full distance transform: test `chamfer_matches_brute_force`).
    let directed = |from: &BoundaryBits, n: usize, to: &BoundaryBits| -> f64 {
        let mut sum = 0.0;
        from.for_each_pixel(|y, x| sum += (to.squared_distance(y, x) as f64).sqrt());
        sum / n as f64
    };
    0.5 * (directed(&ba, na, &bb) + directed(&bb, nb, &ba))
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

    /// Ink mask: value ≥ 0.5.
    fn ink_mask(img: &[f32]) -> Vec<bool> {
        img.iter().map(|&v| v >= 0.5).collect()
    }

    /// Boundary of an ink mask: ink pixels with at least one 4-neighbour that is not ink or outside
    /// the image.
    fn boundary(mask: &[bool], size: usize) -> Vec<bool> {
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
        for size in [9, 23, 40, 64, 65, 130] {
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
