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

/// Like [`rasterize`], by exact area coverage instead of tiny-skia's supersampling: each
/// flattened edge adds its signed area to an accumulation buffer, and a pixel's coverage is the
/// running sum along its row, its magnitude clamped to 1. Exact for contours that do not overlap
/// (holes included: they wind the other way); where contours of one path overlap, a pixel on an
/// edge of both can count the shared part twice. A fifth to a tenth of tiny-skia's cost on the
/// self-check's 40-px images (a mask, a path and an edge list per call there), which draws every
/// part of every new glyph twice.
pub(crate) fn coverage(path: &BezPath, to_pixels: Affine, size: usize) -> Vec<f32> {
    let mut acc = Accumulator::new(size);
    let mut start = kurbo::Point::ZERO;
    let mut last = kurbo::Point::ZERO;
    for el in path.elements() {
        match *el {
            PathEl::MoveTo(a) => {
                acc.line(last, start);
                start = to_pixels * a;
                last = start;
            }
            PathEl::LineTo(a) => {
                let b = to_pixels * a;
                acc.line(last, b);
                last = b;
            }
            PathEl::QuadTo(a, b) => {
                let (p1, p2) = (to_pixels * a, to_pixels * b);
                let d = (last.to_vec2() - 2.0 * p1.to_vec2() + p2.to_vec2()).hypot();
                let n = (ceil((d / (4.0 * FLATTEN_TOLERANCE)).sqrt()) as usize).clamp(1, 64);
                let p0 = last;
                for i in 1..=n {
                    let t = i as f64 / n as f64;
                    let mt = 1.0 - t;
                    let q = (p0.to_vec2() * (mt * mt) + p1.to_vec2() * (2.0 * mt * t) + p2.to_vec2() * (t * t)).to_point();
                    acc.line(last, q);
                    last = q;
                }
            }
            PathEl::CurveTo(a, b, c) => {
                let (p1, p2, p3) = (to_pixels * a, to_pixels * b, to_pixels * c);
                let p0 = last;
                let d = (p0.to_vec2() - 2.0 * p1.to_vec2() + p2.to_vec2()).hypot().max((p1.to_vec2() - 2.0 * p2.to_vec2() + p3.to_vec2()).hypot());
                let n = (ceil((3.0 * d / (4.0 * FLATTEN_TOLERANCE)).sqrt()) as usize).clamp(1, 64);
                for i in 1..=n {
                    let t = i as f64 / n as f64;
                    let mt = 1.0 - t;
                    let q = (p0.to_vec2() * (mt * mt * mt) + p1.to_vec2() * (3.0 * mt * mt * t) + p2.to_vec2() * (3.0 * mt * t * t) + p3.to_vec2() * (t * t * t)).to_point();
                    acc.line(last, q);
                    last = q;
                }
            }
            PathEl::ClosePath => {
                acc.line(last, start);
                last = start;
            }
        }
    }
    acc.line(last, start);
    acc.finish()
}

/// `v.floor()` by a cast (the same value for |v| < 2⁶³, +0 for −0): without SSE4.1, which
/// x86-64's baseline lacks, `f64::floor` is a call into libm, and [`Accumulator`] takes two per
/// row an edge crosses.
fn floor(v: f64) -> f64 {
    let t = v as i64 as f64;
    if t > v { t - 1.0 } else { t }
}

/// `v.ceil()` by a cast ([`floor`]).
fn ceil(v: f64) -> f64 {
    let t = v as i64 as f64;
    if t < v { t + 1.0 } else { t }
}

/// Largest distance (px) between a curve and the lines [`coverage`] draws it with.
const FLATTEN_TOLERANCE: f64 = 0.05;

/// Signed-area accumulation buffer of [`coverage`]: `size` rows of `size + 2` cells (the last two
/// take what edges at the right border deposit past the last pixel).
struct Accumulator {
    size: usize,
    cells: Vec<f32>,
}

impl Accumulator {
    fn new(size: usize) -> Accumulator {
        Accumulator { size, cells: vec![0.0; size * (size + 2)] }
    }

    /// Adds the line p → q, clipped to the image: above and below it nothing, left and right of it
    /// the part outside is moved onto the border (it still covers what lies right of it).
    fn line(&mut self, p: kurbo::Point, q: kurbo::Point) {
        if p.y == q.y || !(p.x.is_finite() && p.y.is_finite() && q.x.is_finite() && q.y.is_finite()) {
            return;
        }
        let w = self.size as f64;
        let at = |t: f64| kurbo::Point::new((p.x + t * (q.x - p.x)).clamp(0.0, w), p.y + t * (q.y - p.y));
        if (0.0..=w).contains(&p.x) && (0.0..=w).contains(&q.x) {
            // Inside the image's columns (most lines): nothing to split.
            self.clipped(at(0.0), at(1.0));
            return;
        }
        // Split where the line crosses x = 0 and x = size, so that clamping x keeps it straight.
        let mut ts = [0.0, 1.0, 1.0, 1.0];
        let mut n = 1;
        for edge in [0.0, w] {
            let t = (edge - p.x) / (q.x - p.x);
            if t > 0.0 && t < 1.0 {
                ts[n] = t;
                n += 1;
            }
        }
        ts[n] = 1.0;
        ts[..=n].sort_by(f64::total_cmp);
        for k in 0..n {
            self.clipped(at(ts[k]), at(ts[k + 1]));
        }
    }

    /// A line with 0 ≤ x ≤ size (font-rs's accumulation, with the rows clipped).
    fn clipped(&mut self, p: kurbo::Point, q: kurbo::Point) {
        if p.y == q.y {
            return;
        }
        let (dir, p, q) = if p.y < q.y { (1.0, p, q) } else { (-1.0, q, p) };
        let h = self.size as f64;
        if q.y <= 0.0 || p.y >= h {
            return;
        }
        let dxdy = (q.x - p.x) / (q.y - p.y);
        let y0 = p.y.max(0.0);
        let y1 = q.y.min(h);
        let mut x = p.x + (y0 - p.y) * dxdy;
        let stride = self.size + 2;
        let mut row = y0 as usize; // y0 ≥ 0: the cast is its floor
        while (row as f64) < y1 {
            let top = (row as f64).max(y0);
            let bottom = ((row + 1) as f64).min(y1);
            let dy = bottom - top;
            let xnext = x + dxdy * dy;
            let d = (dy * dir) as f32;
            let line = &mut self.cells[row * stride..(row + 1) * stride];
            let (x0, x1) = if x < xnext { (x, xnext) } else { (xnext, x) };
            let x0f = floor(x0);
            let x0i = x0f as usize;
            let x1c = ceil(x1);
            let x1i = x1c as usize;
            if x1i <= x0i + 1 {
                // Within one pixel column: the area right of the line's mean x in that pixel.
                let xm = (0.5 * (x + xnext) - x0f) as f32;
                line[x0i] += d - d * xm;
                line[x0i + 1] += d * xm;
            } else {
                let s = (1.0 / (x1 - x0)) as f32;
                let x0r = (x0 - x0f) as f32;
                let a0 = 0.5 * s * (1.0 - x0r) * (1.0 - x0r);
                let x1r = (x1 - x1c + 1.0) as f32;
                let am = 0.5 * s * x1r * x1r;
                line[x0i] += d * a0;
                if x1i == x0i + 2 {
                    line[x0i + 1] += d * (1.0 - a0 - am);
                } else {
                    let a1 = s * (1.5 - x0r);
                    line[x0i + 1] += d * (a1 - a0);
                    for c in &mut line[x0i + 2..x1i - 1] {
                        *c += d * s;
                    }
                    let a2 = a1 + (x1i - x0i - 3) as f32 * s;
                    line[x1i - 1] += d * (1.0 - a2 - am);
                }
                line[x1i] += d * am;
            }
            x = xnext;
            row += 1;
        }
    }

    /// The coverage image, made in place of the cells (row `y` moves from `y·(size + 2)` down to
    /// `y·size`, never over a cell not read yet).
    fn finish(self) -> Vec<f32> {
        let n = self.size;
        let mut cells = self.cells;
        for y in 0..n {
            let mut sum = 0f32;
            for x in 0..n {
                sum += cells[y * (n + 2) + x];
                cells[y * n + x] = sum.abs().min(1.0);
            }
        }
        cells.truncate(n * n);
        cells
    }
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
    std::fs::write(path, png_bytes(img, width, height)?)
}

/// The PNG file of a grey image (as [`save_png`] writes it), in memory.
pub fn png_bytes(img: &[f32], width: usize, height: usize) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().map_err(std::io::Error::other)?;
    let data: Vec<u8> = img.iter().map(|&v| 255 - (v.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
    w.write_image_data(&data).map_err(std::io::Error::other)?;
    w.finish().map_err(std::io::Error::other)?;
    Ok(out)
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
    fn coverage_is_the_area_of_the_outline_in_each_pixel() {
        let em = Rect::new(0.0, 0.0, 1000.0, 1000.0);
        // A square from (1.25, 2.5) to (5.75, 6) px with a square hole (3, 3)–(4, 4), drawn the other way.
        let mut p = square(125.0, 400.0, 575.0, 750.0);
        p.extend(square(300.0, 600.0, 400.0, 700.0).reverse_subpaths());
        let img = coverage(&p, em_to_pixels(em, 10), 10);
        let area: f32 = img.iter().sum();
        assert!((area - (4.5 * 3.5 - 1.0)).abs() < 1e-4, "area {area}");
        let at = |i: usize, j: usize| img[j * 10 + i];
        assert!((at(1, 2) - 0.75 * 0.5).abs() < 1e-5, "{}", at(1, 2)); // corner pixel
        assert!((at(2, 4) - 1.0).abs() < 1e-5 && at(3, 3).abs() < 1e-5 && (at(5, 5) - 0.75).abs() < 1e-5);
        // Ink beyond the image on every side is cut off, not folded in.
        let big = coverage(&square(-500.0, -500.0, 1500.0, 550.0), em_to_pixels(em, 10), 10);
        assert!(big[..40].iter().all(|&v| v.abs() < 1e-6) && big[50..].iter().all(|&v| (v - 1.0).abs() < 1e-5), "{big:?}");
        assert!(big[40..50].iter().all(|&v| (v - 0.5).abs() < 1e-5));
    }

    #[test]
    fn coverage_agrees_with_the_supersampled_rasteriser_on_curves() {
        let em = Rect::new(0.0, 0.0, 1000.0, 1000.0);
        let circle = kurbo::Circle::new((480.0, 530.0), 310.0).to_path(0.1);
        let mut ring = circle.clone();
        ring.extend(kurbo::Circle::new((480.0, 530.0), 150.0).to_path(0.1).reverse_subpaths());
        for (p, size) in [(&circle, 40), (&ring, 40), (&ring, 64)] {
            let a = coverage(p, em_to_pixels(em, size), size);
            let b = rasterize_em(p, em, size);
            let mean = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f32>() / (size * size) as f32;
            let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max);
            assert!(mean < 0.005 && worst < 0.15, "size {size}: mean {mean}, worst {worst}");
        }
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
