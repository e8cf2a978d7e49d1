//! The paper's losses (section "Loss"): pixel L1, overlap, centroid and inertia.
//!
//! All four are computed on (B, S, S) images with values in [0, 1] (the synthesised image `s` is the
//! plain sum of the warped parts, so overlaps exceed 1).
//!
//! **Resolution.** The paper computed moments in pixel units on 256×256 images. Here moments use
//! normalised coordinates `u = (i + 0.5)/S ∈ (0, 1)` and the mass is the *mean* intensity, so the
//! terms do not depend on the image size. Converting the paper's weights:
//! * centroid: a centroid distance in 256-px units is 256 × the normalised one, so
//!   `γ_norm = 256 · γ_paper` (5e-2 → 12.8);
//! * inertia: Ψ in pixel units is Σ over 256² pixels of (256 u)² terms, i.e. 256⁴ × our Ψ
//!   (mean over pixels, normalised coordinates), so `θ_norm = 256⁴ · θ_paper` (1e-8 → 42.95).
//!
//! Pixel L1 (a mean) and overlap (a ratio) are already resolution independent.

use candle_core::{Result, Tensor};
use serde::{Deserialize, Serialize};

/// Loss weights in this module's normalised units (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossWeights {
    pub pixel: f64,
    pub overlap: f64,
    pub centroid: f64,
    pub inertia: f64,
}

/// The image side the paper's weights were tuned for.
pub(crate) const PAPER_SIZE: f64 = 256.0;

impl LossWeights {
    /// Converts weights given in the paper's units (256-px moments) into normalised units.
    pub fn from_paper(pixel: f64, overlap: f64, centroid: f64, inertia: f64) -> LossWeights {
        LossWeights { pixel, overlap, centroid: centroid * PAPER_SIZE, inertia: inertia * PAPER_SIZE.powi(4) }
    }
    /// The paper's table: NL01/NL02 pixel 1, overlap "0 or 1" (we use 1); NL03 1, 1, 5e-2, 1e-8.
    pub fn paper(layout_class: &str) -> LossWeights {
        match layout_class {
            "NL03" => LossWeights::from_paper(1.0, 1.0, 5e-2, 1e-8),
            _ => LossWeights::from_paper(1.0, 1.0, 0.0, 0.0),
        }
    }
}

/// Per-term values (batch means), for logging.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct LossTerms {
    pub pixel: f32,
    pub overlap: f32,
    pub centroid: f32,
    pub inertia: f32,
    pub total: f32,
}

/// Coordinate maps (1, S, S): u (column) and v (row), normalised to (0, 1).
fn coords(s: usize, dev: &candle_core::Device) -> Result<(Tensor, Tensor)> {
    let r: Vec<f32> = (0..s).map(|i| (i as f32 + 0.5) / s as f32).collect();
    let u = Tensor::new(r.as_slice(), dev)?.reshape((1, 1, s))?.broadcast_as((1, s, s))?.contiguous()?;
    let v = Tensor::new(r.as_slice(), dev)?.reshape((1, s, 1))?.broadcast_as((1, s, s))?.contiguous()?;
    Ok((u, v))
}

/// (mass, centroid u, centroid v, inertia Ψ) per image, each (B,), mass the mean intensity.
pub(crate) fn moments(img: &Tensor) -> Result<(Tensor, Tensor, Tensor, Tensor)> {
    let (_b, s, _) = img.dims3()?;
    let (u, v) = coords(s, img.device())?;
    let n = (s * s) as f64;
    let m = (img.sum((1, 2))? / n)?;
    let m_safe = (&m + 1e-6)?;
    let mu = (img.broadcast_mul(&u)?.sum((1, 2))? / n)?;
    let mv = (img.broadcast_mul(&v)?.sum((1, 2))? / n)?;
    let muu = (img.broadcast_mul(&u.sqr()?)?.sum((1, 2))? / n)?;
    let mvv = (img.broadcast_mul(&v.sqr()?)?.sum((1, 2))? / n)?;
    let cu = (&mu / &m_safe)?;
    let cv = (&mv / &m_safe)?;
    let inertia = ((muu - (mu.sqr()? / &m_safe)?)? + (mvv - (mv.sqr()? / &m_safe)?)?)?;
    Ok((m, cu, cv, inertia))
}

/// The weighted loss of synthesised images `s` against targets `c` (both (B, S, S)).
pub(crate) fn car_loss(s: &Tensor, c: &Tensor, w: &LossWeights) -> Result<(Tensor, LossTerms)> {
    let pixel = (s - c)?.abs()?.mean_all()?;
    let over = (s - 1.0)?.clamp(0.0, 1.0)?.sum((1, 2))?;
    let overlap = (over / (s.sum((1, 2))? + 1e-6)?)?.mean_all()?;
    let mut total = (&pixel * w.pixel)?;
    total = (total + (&overlap * w.overlap)?)?;
    let (mut centroid, mut inertia) = (0f32, 0f32);
    if w.centroid != 0.0 || w.inertia != 0.0 {
        let (_, su, sv, si) = moments(s)?;
        let (_, cu, cv, ci) = moments(c)?;
        let cent = ((((su - cu)?.abs()? + (sv - cv)?.abs()?)? * 0.5)?).mean_all()?;
        let iner = (si - ci)?.abs()?.mean_all()?;
        centroid = cent.to_scalar()?;
        inertia = iner.to_scalar()?;
        total = (total + (cent * w.centroid)?)?;
        total = (total + (iner * w.inertia)?)?;
    }
    let terms = LossTerms {
        pixel: pixel.to_scalar()?,
        overlap: overlap.to_scalar()?,
        centroid,
        inertia,
        total: total.to_scalar()?,
    };
    Ok((total, terms))
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    #[test]
    fn moments_of_a_box_and_overlap_of_a_double_stroke() {
        let dev = Device::Cpu;
        let s = 8;
        // Ink in columns 0..4, all rows: centroid u = 0.25, v = 0.5.
        let mut a = vec![0f32; s * s];
        for j in 0..s {
            for i in 0..4 {
                a[j * s + i] = 1.0;
            }
        }
        let t = Tensor::from_vec(a.clone(), (1, s, s), &dev).unwrap();
        let (m, cu, cv, inertia) = moments(&t).unwrap();
        assert!((m.to_vec1::<f32>().unwrap()[0] - 0.5).abs() < 1e-5);
        assert!((cu.to_vec1::<f32>().unwrap()[0] - 0.25).abs() < 1e-4);
        assert!((cv.to_vec1::<f32>().unwrap()[0] - 0.5).abs() < 1e-4);
        // Discrete variance: u over 4 columns (spacing 1/8) + v over 8 rows, times mass 0.5.
        let var = |n: usize| (n * n - 1) as f32 / 12.0 / 64.0;
        let want = 0.5 * (var(4) + var(8));
        assert!((inertia.to_vec1::<f32>().unwrap()[0] - want).abs() < 1e-4);
        // Doubling the image: every inked pixel is 2 → overlap = Σ1 / Σ2 = 0.5; target = single.
        let s2 = (&t * 2.0).unwrap();
        let w = LossWeights::paper("NL01");
        let (_, terms) = car_loss(&s2, &t, &w).unwrap();
        assert!((terms.overlap - 0.5).abs() < 1e-4, "{terms:?}");
        assert!((terms.pixel - 0.5).abs() < 1e-5);
        // Paper weights converted to normalised units.
        let w3 = LossWeights::paper("NL03");
        assert!((w3.centroid - 12.8).abs() < 1e-9 && (w3.inertia - 42.94967296).abs() < 1e-6);
    }
}
