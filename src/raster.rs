//! Rasterising outlines into grayscale images (row-major, `size × size`, values in [0, 1], 1 = ink).
//!
//! Used by the CAR model (training images and inference inputs) and by the evaluation harness.
//! Two coordinate conventions matter here:
//!
//! * **pixels**: x to the right, y down, the image covering `[0, size]²` (pixel `(i, j)` is the
//!   square `[i, i+1] × [j, j+1]`, its centre at `i + 0.5`);
//! * **normalised** (the PyTorch `affine_grid`/`grid_sample` convention with
//!   `align_corners=False`): the image covering `[-1, 1]²`, x right, y down, so that
//!   `x_n = 2 x_px / size − 1`.
//!
//! A *character* is drawn in its em box (em box → image square, y flipped). A *component* is drawn
//! **centred**, as in the paper: its ink bounding-box centre moved to the image centre, at the same
//! scale as the em box (no resizing), so a component is as large in its image as it is in its own
//! glyph.

use kurbo::{Affine, BezPath, PathEl, Rect, Shape};
use tiny_skia::{FillRule, Mask, PathBuilder, Transform};

/// Fills `path` (non-zero winding, anti-aliased) after mapping it with `to_pixels` into a
/// `size × size` image. Returns `size²` values in [0, 1], row-major, row 0 at the top.
pub(crate) fn rasterize(path: &BezPath, to_pixels: Affine, size: usize) -> Vec<f32> {
    fill(path, to_pixels, size, true)
}

/// A character in its em box, without anti-aliasing (0 or 1 per pixel centre): for comparisons
/// that threshold the ink anyway (the chamfer of `crate::rebuild`), at a fraction of the cost.
pub fn rasterize_em_aliased(path: &BezPath, em: Rect, size: usize) -> Vec<f32> {
    fill(path, em_to_pixels(em, size), size, false)
}

fn fill(path: &BezPath, to_pixels: Affine, size: usize, anti_alias: bool) -> Vec<f32> {
    let mut out = vec![0f32; size * size];
    let Some(mut mask) = Mask::new(size as u32, size as u32) else { return out };
    let mut pb = PathBuilder::new();
    let p = |pt: kurbo::Point| {
        let q = to_pixels * pt;
        (q.x as f32, q.y as f32)
    };
    let mut open = false;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(a) => {
                if open {
                    pb.close();
                }
                let (x, y) = p(a);
                pb.move_to(x, y);
                open = true;
            }
            PathEl::LineTo(a) => {
                let (x, y) = p(a);
                pb.line_to(x, y);
            }
            PathEl::QuadTo(a, b) => {
                let (ax, ay) = p(a);
                let (bx, by) = p(b);
                pb.quad_to(ax, ay, bx, by);
            }
            PathEl::CurveTo(a, b, c) => {
                let (ax, ay) = p(a);
                let (bx, by) = p(b);
                let (cx, cy) = p(c);
                pb.cubic_to(ax, ay, bx, by, cx, cy);
            }
            PathEl::ClosePath => {
                pb.close();
                open = false;
            }
        }
    }
    if open {
        pb.close();
    }
    if let Some(tp) = pb.finish() {
        mask.fill_path(&tp, FillRule::Winding, anti_alias, Transform::identity());
        for (o, &m) in out.iter_mut().zip(mask.data()) {
            *o = m as f32 / 255.0;
        }
    }
    out
}

/// Font units (y up) → pixels (y down) mapping the em box onto the image square.
pub(crate) fn em_to_pixels(em: Rect, size: usize) -> Affine {
    let s = size as f64;
    let sx = s / em.width();
    let sy = s / em.height();
    // x_px = (x - x0) * sx ; y_px = (y1 - y) * sy
    Affine::new([sx, 0.0, 0.0, -sy, -em.x0 * sx, em.y1 * sy])
}

/// Font units → pixels for a component drawn centred: the centre of `ink` (the component's ink
/// bounding box) goes to the image centre, at the em box's scale.
pub(crate) fn centred_to_pixels(em: Rect, ink: Rect, size: usize) -> Affine {
    let s = size as f64;
    let sx = s / em.width();
    let sy = s / em.height();
    let c = ink.center();
    // x_px = (x - cx) * sx + s/2 ; y_px = (cy - y) * sy + s/2
    Affine::new([sx, 0.0, 0.0, -sy, s / 2.0 - c.x * sx, s / 2.0 + c.y * sy])
}

/// Pixels → normalised coordinates (`[0, size]² → [-1, 1]²`).
pub(crate) fn pixels_to_normalised(size: usize) -> Affine {
    let k = 2.0 / size as f64;
    Affine::new([k, 0.0, 0.0, k, -1.0, -1.0])
}

/// A character in its em box.
pub fn rasterize_em(path: &BezPath, em: Rect, size: usize) -> Vec<f32> {
    rasterize(path, em_to_pixels(em, size), size)
}

/// A component centred on its ink bounding box (computed here).
pub fn rasterize_centred(path: &BezPath, em: Rect, size: usize) -> Vec<f32> {
    let ink = path.bounding_box();
    rasterize(path, centred_to_pixels(em, ink, size), size)
}

/// Ink intersection-over-union of two images thresholded at 0.5 (1.0 when both are empty).
pub fn ink_iou(a: &[f32], b: &[f32]) -> f64 {
    let (mut i, mut u) = (0usize, 0usize);
    for (&x, &y) in a.iter().zip(b) {
        let (x, y) = (x >= 0.5, y >= 0.5);
        i += (x && y) as usize;
        u += (x || y) as usize;
    }
    if u == 0 { 1.0 } else { i as f64 / u as f64 }
}

/// Writes a grayscale image as PNG (ink black on white), for debugging and reports.
pub fn save_png(path: &std::path::Path, img: &[f32], width: usize, height: usize) -> std::io::Result<()> {
    let file = std::fs::File::create(path)?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width as u32, height as u32);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(std::io::Error::other)?;
    let data: Vec<u8> = img.iter().map(|&v| 255 - (v.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
    w.write_image_data(&data).map_err(std::io::Error::other)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> BezPath {
        let mut p = BezPath::new();
        p.move_to((x0, y0));
        p.line_to((x1, y0));
        p.line_to((x1, y1));
        p.line_to((x0, y1));
        p.close_path();
        p
    }

    #[test]
    fn em_mapping_flips_y_and_fills_the_right_quadrant() {
        // Em box 0..1000 x -120..880; a square in the upper-left quarter of the em box.
        let em = Rect::new(0.0, -120.0, 1000.0, 880.0);
        let img = rasterize_em(&square(0.0, 380.0, 500.0, 880.0), em, 8);
        for j in 0..8 {
            for i in 0..8 {
                let v = img[j * 8 + i];
                let want = if i < 4 && j < 4 { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-6, "pixel ({i},{j}) = {v}");
            }
        }
    }

    #[test]
    fn centred_mapping_moves_ink_centre_to_image_centre() {
        let em = Rect::new(0.0, 0.0, 1000.0, 1000.0);
        // A 250×500 box in the lower-right corner of the em box.
        let img = rasterize_centred(&square(700.0, 0.0, 950.0, 500.0), em, 16);
        let (mut m, mut mx, mut my) = (0.0, 0.0, 0.0);
        for j in 0..16 {
            for i in 0..16 {
                let v = img[j * 16 + i] as f64;
                m += v;
                mx += v * (i as f64 + 0.5);
                my += v * (j as f64 + 0.5);
            }
        }
        assert!((m - 4.0 * 8.0).abs() < 1e-3, "area {m}"); // same scale: 4×8 pixels
        assert!((mx / m - 8.0).abs() < 1e-3 && (my / m - 8.0).abs() < 1e-3);
    }
}
