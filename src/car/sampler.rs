//! Differentiable affine grid + bilinear sampler (candle has no `grid_sample`).
//!
//! Semantics are those of PyTorch `F.affine_grid(theta, size, align_corners=False)` followed by
//! `F.grid_sample(img, grid, mode="bilinear", padding_mode="zeros", align_corners=False)`:
//! `theta` (N, 2, 3) maps **output** normalised coordinates `(x, y, 1)` (x right, y down, the image
//! covering [-1, 1]²) to the normalised coordinates where the input is sampled.
//!
//! Gradients flow to `theta` through the bilinear weights (and to the image through `gather`);
//! the integer corner indices are computed from detached values.

use candle_core::{DType, Device, Result, Tensor};

/// The (H·W, 3) grid of output pixel centres in normalised coordinates, rows `[x, y, 1]`, in
/// row-major pixel order.
pub fn base_grid(h: usize, w: usize, device: &Device) -> Result<Tensor> {
    let mut v = Vec::with_capacity(h * w * 3);
    for j in 0..h {
        let y = (2 * j + 1) as f32 / h as f32 - 1.0;
        for i in 0..w {
            let x = (2 * i + 1) as f32 / w as f32 - 1.0;
            v.extend_from_slice(&[x, y, 1.0]);
        }
    }
    Tensor::from_vec(v, (h * w, 3), device)
}

/// `affine_grid`: theta (N, 2, 3) → sampling coordinates (N, H·W, 2).
pub fn affine_grid(theta: &Tensor, h: usize, w: usize) -> Result<Tensor> {
    let (gx, gy) = affine_grid_xy(theta, h, w)?;
    Tensor::stack(&[gx, gy], 2)
}

/// The x and y sampling coordinates, each (N, H·W), as plain broadcast arithmetic.
fn affine_grid_xy(theta: &Tensor, h: usize, w: usize) -> Result<(Tensor, Tensor)> {
    let base = base_grid(h, w, theta.device())?.to_dtype(theta.dtype())?;
    let x = base.narrow(1, 0, 1)?.reshape((1, h * w))?;
    let y = base.narrow(1, 1, 1)?.reshape((1, h * w))?;
    let n = theta.dim(0)?;
    let t = theta.reshape((n, 6))?;
    let c = |k: usize| t.narrow(1, k, 1); // (N, 1)
    let gx = (x.broadcast_mul(&c(0)?)? + y.broadcast_mul(&c(1)?)?)?.broadcast_add(&c(2)?)?;
    let gy = (x.broadcast_mul(&c(3)?)? + y.broadcast_mul(&c(4)?)?)?.broadcast_add(&c(5)?)?;
    Ok((gx, gy))
}

/// `grid_sample` of images (N, H, W) at `grid` (N, H_out·W_out, 2) → (N, H_out·W_out).
pub fn grid_sample(img: &Tensor, grid: &Tensor) -> Result<Tensor> {
    let gx = grid.narrow(2, 0, 1)?.squeeze(2)?;
    let gy = grid.narrow(2, 1, 1)?.squeeze(2)?;
    grid_sample_xy(img, &gx, &gy)
}

/// `grid_sample` with the x and y coordinates given separately, each (N, H_out·W_out).
pub fn grid_sample_xy(img: &Tensor, gx: &Tensor, gy: &Tensor) -> Result<Tensor> {
    let (_n, h, w) = img.dims3()?;
    let (hp, wp) = (h + 2, w + 2);
    // Zero padding of one pixel on every side: out-of-range corners read zeros.
    let padded = img.pad_with_zeros(1, 1, 1)?.pad_with_zeros(2, 1, 1)?.flatten_from(1)?.contiguous()?;
    // Normalised → padded pixel coordinates (pixel centres at integer + 1 in the padded image).
    let px = (((gx + 1.0)? * (w as f64 / 2.0))? + 0.5)?;
    let py = (((gy + 1.0)? * (h as f64 / 2.0))? + 0.5)?;
    let fx = px.detach().floor()?;
    let fy = py.detach().floor()?;
    let wx1 = (&px - &fx)?;
    let wy1 = (&py - &fy)?;
    let wx0 = (1.0 - &wx1)?;
    let wy0 = (1.0 - &wy1)?;
    let maxx = (wp - 1) as f64;
    let maxy = (hp - 1) as f64;
    let x0 = fx.clamp(0.0, maxx)?;
    let x1 = (&fx + 1.0)?.clamp(0.0, maxx)?;
    let y0 = (fy.clamp(0.0, maxy)? * wp as f64)?;
    let y1 = ((&fy + 1.0)?.clamp(0.0, maxy)? * wp as f64)?;
    let idx = |y: &Tensor, x: &Tensor| -> Result<Tensor> { (y + x)?.to_dtype(DType::U32)?.contiguous() };
    let v00 = padded.gather(&idx(&y0, &x0)?, 1)?;
    let v01 = padded.gather(&idx(&y0, &x1)?, 1)?;
    let v10 = padded.gather(&idx(&y1, &x0)?, 1)?;
    let v11 = padded.gather(&idx(&y1, &x1)?, 1)?;
    let top = ((v00 * &wx0)? + (v01 * &wx1)?)?;
    let bottom = ((v10 * &wx0)? + (v11 * &wx1)?)?;
    (top * wy0)? + (bottom * wy1)?
}

/// Warps images (N, H, W) by theta (N, 2, 3) → (N, H, W).
pub fn warp(img: &Tensor, theta: &Tensor) -> Result<Tensor> {
    let (n, h, w) = img.dims3()?;
    let (gx, gy) = affine_grid_xy(theta, h, w)?;
    grid_sample_xy(img, &gx, &gy)?.reshape((n, h, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Var;

    pub fn blob(size: usize) -> Vec<f32> {
        // A smooth asymmetric blob plus a hard-edged bar, so that both smooth and edge pixels count.
        let mut v = vec![0f32; size * size];
        for j in 0..size {
            for i in 0..size {
                let x = i as f32 / size as f32 - 0.4;
                let y = j as f32 / size as f32 - 0.55;
                v[j * size + i] = (-(x * x * 18.0 + y * y * 9.0)).exp();
                if (3..6).contains(&i) && j > 4 {
                    v[j * size + i] = 1.0;
                }
            }
        }
        v
    }

    #[test]
    fn identity_reproduces_the_input() {
        let dev = Device::Cpu;
        let s = 16;
        let img = Tensor::from_vec(blob(s), (1, s, s), &dev).unwrap();
        let theta = Tensor::new(&[[[1f32, 0., 0.], [0., 1., 0.]]], &dev).unwrap();
        let out = warp(&img, &theta).unwrap();
        let d = (out - &img).unwrap().abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
        assert!(d < 1e-5, "max diff {d}");
    }

    #[test]
    fn translation_by_one_pixel_shifts_and_pads_with_zeros() {
        let dev = Device::Cpu;
        let s = 8;
        let v = blob(s);
        let img = Tensor::from_vec(v.clone(), (1, s, s), &dev).unwrap();
        // Sampling at x + 2/s (one pixel to the right) moves content one pixel to the left.
        let t = 2.0 / s as f32;
        let theta = Tensor::new(&[[[1f32, 0., t], [0., 1., 0.]]], &dev).unwrap();
        let out: Vec<f32> = warp(&img, &theta).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        for j in 0..s {
            for i in 0..s {
                let want = if i + 1 < s { v[j * s + i + 1] } else { 0.0 };
                assert!((out[j * s + i] - want).abs() < 1e-5, "({i},{j})");
            }
        }
    }

    #[test]
    fn gradient_wrt_theta_matches_finite_differences() {
        // In f64 with a small step, so that (almost) no sample crosses a pixel boundary, where
        // bilinear interpolation has kinks.
        let dev = Device::Cpu;
        let s = 12;
        let img = Tensor::from_vec(blob(s), (1, s, s), &dev).unwrap().to_dtype(DType::F64).unwrap();
        let weights = Tensor::from_vec((0..s * s).map(|k| ((k * 7919) % 13) as f64 / 13.0).collect(), (1, s, s), &dev)
            .unwrap();
        // Irrational-looking values: no sample lands exactly on a pixel boundary (a kink).
        let th0 = [0.8317f64, 0.1123, 0.0719, -0.0931, 1.1687, -0.1291];
        let loss = |th: &Tensor| -> Tensor { (warp(&img, th).unwrap() * &weights).unwrap().sum_all().unwrap() };
        let var = Var::from_tensor(&Tensor::from_vec(th0.to_vec(), (1, 2, 3), &dev).unwrap()).unwrap();
        let grads = loss(var.as_tensor()).backward().unwrap();
        let g: Vec<f64> = grads.get(var.as_tensor()).unwrap().flatten_all().unwrap().to_vec1().unwrap();
        let eps = 1e-6;
        for k in 0..6 {
            let mut p = th0;
            p[k] += eps;
            let mut m = th0;
            m[k] -= eps;
            let lp = loss(&Tensor::from_vec(p.to_vec(), (1, 2, 3), &dev).unwrap()).to_scalar::<f64>().unwrap();
            let lm = loss(&Tensor::from_vec(m.to_vec(), (1, 2, 3), &dev).unwrap()).to_scalar::<f64>().unwrap();
            let fd = (lp - lm) / (2.0 * eps);
            assert!((fd - g[k]).abs() <= 1e-3 * fd.abs().max(1.0), "theta[{k}]: analytic {} vs fd {fd}", g[k]);
        }
        assert!(g.iter().all(|x| x.abs() > 0.05), "gradient is trivially small: {g:?}");
    }
}
