//! Coordinate frames: the model works on images (theta in PyTorch's normalised convention);
//! placements are font-unit affines applied to the control points. Every conversion is exact.

use kurbo::{Affine, Rect};

use crate::raster;

/// Theta (PyTorch convention, row-major `[a, b, tx, c, d, ty]`, output normalised coordinates →
/// input sampling coordinates) as the kurbo affine of the same map.
pub fn theta_affine(t: &[f32; 6]) -> Affine {
    let t: Vec<f64> = t.iter().map(|&x| x as f64).collect();
    Affine::new([t[0], t[3], t[1], t[4], t[2], t[5]])
}

/// Font units → normalised coordinates of the character image (em box → [-1, 1]², y down).
pub fn em_to_normalised(em: Rect) -> Affine {
    raster::pixels_to_normalised(1) * raster::em_to_pixels(em, 1)
}

/// Font units → normalised coordinates of a part image centred on `ink` at the em scale.
pub fn centred_to_normalised(em: Rect, ink: Rect) -> Affine {
    raster::pixels_to_normalised(1) * raster::centred_to_pixels(em, ink, 1)
}

/// The font-unit affine that puts a part (ink box `ink`) where the sampler would: theta maps
/// output to input, so points move by its inverse; the part image was centred on `ink`, and the
/// output image is the em box. `A = E⁻¹ · θ⁻¹ · K`.
pub fn theta_to_font_affine(theta: &[f32; 6], em: Rect, ink: Rect) -> Affine {
    em_to_normalised(em).inverse() * theta_inverse(theta) * centred_to_normalised(em, ink)
}

/// How points move under theta (which maps output to input): its inverse; a degenerate theta
/// leaves them in place.
fn theta_inverse(theta: &[f32; 6]) -> Affine {
    let t = theta_affine(theta);
    if t.determinant().abs() > 1e-9 { t.inverse() } else { Affine::IDENTITY }
}

/// The font-unit correction a prior-framed model's theta makes: the part image was the part at its
/// prior placement drawn in the em box, so `A = E⁻¹ · θ⁻¹ · E` (applied after the prior).
pub fn theta_to_font_residual(theta: &[f32; 6], em: Rect) -> Affine {
    let e = em_to_normalised(em);
    e.inverse() * theta_inverse(theta) * e
}
